"""Bags: rosbag2-compatible MCAP recording, reading and recovery (ROS-free).

The recorder and replay nodes are thin rclpy layers over this package; everything here works
on serialized CDR bytes and needs only ``mcap`` (plus ``mcap_ros2`` to decode messages).
Run analysis and plots of recorded runs are in :mod:`ipmc_motor_ros.runs`.
"""

from .errors import BagError, BagReadError, BagWriteError, MessageDefinitionError
from .reader import BagMessage, BagReader, TopicInfo
from .writer import BagWriter, WrittenBag

__all__ = [
    'BagError', 'BagReadError', 'BagWriteError', 'MessageDefinitionError',
    'BagMessage', 'BagReader', 'TopicInfo', 'BagWriter', 'WrittenBag',
]
