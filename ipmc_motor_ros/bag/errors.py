"""Small error classes of the bag layer (one module, as in rosbags)."""


class BagError(Exception):
    """Base class of every error the bag layer raises on purpose; the message is one line."""


class BagReadError(BagError):
    """A bag or MCAP file is missing, unreadable, corrupt, truncated or not a ROS 2 bag."""


class BagWriteError(BagError):
    """A bag cannot be created or written (existing path, unwritable directory, full disk)."""


class MessageDefinitionError(BagError):
    """A ROS message definition (``.msg`` file) cannot be found or parsed."""
