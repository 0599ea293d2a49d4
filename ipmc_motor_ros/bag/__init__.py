"""Bags: rosbag2-compatible MCAP recording, reading, recovery and summaries (ROS-free).

The recorder and replay nodes are thin rclpy layers over this package; everything here works
on serialized CDR bytes and needs only ``mcap`` (plus ``mcap_ros2`` to decode messages).
"""

from .errors import BagError, BagReadError, BagWriteError, MessageDefinitionError
from .reader import BagMessage, BagReader, TopicInfo
from .writer import BagWriter, WrittenBag

__all__ = [
    'BagError', 'BagReadError', 'BagWriteError', 'MessageDefinitionError',
    'BagMessage', 'BagReader', 'TopicInfo', 'BagWriter', 'WrittenBag',
]
