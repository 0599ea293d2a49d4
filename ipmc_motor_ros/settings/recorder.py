"""recorder_node's settings: what to record and how the bag is written; ROS-free.

Every one read-only (a recording's settings do not change under it); defaults in
``config/recorder_node.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..bag.writer import COMPRESSIONS
from ..model import limits as lim
from .schema import Settings, setting


@dataclass(frozen=True)
class RecorderSettings(Settings):
    """Every recorder_node parameter."""

    NODE = 'recorder_node'

    output: str = setting('output', 'bag directory to create (empty: runs/<timestamp>)',
                          read_only=True)
    topics: tuple[str, ...] = setting(
        'topics', 'topics to record (relative names resolve in this namespace)',
        read_only=True)
    all_topics: bool = setting(
        'all_topics', 'record every topic that has a publisher (except rosout, '
        'parameter_events and hidden topics: a name part starting with _)', read_only=True)
    chunk_size_bytes: int = setting('chunk_size', 'uncompressed MCAP chunk size (SIGKILL '
                                    'loses at most one)', 'bytes', *lim.CHUNK_SIZE_RANGE_BYTES,
                                    read_only=True)
    chunk_interval_s: float = setting('chunk_interval', 'close a chunk after this long too '
                                      '(0: by size only)', 's',
                                      *lim.TIMEOUT_RANGE_S, read_only=True)
    max_file_size_bytes: int = setting('max_file_size', 'start a new _<n>.mcap file after '
                                       'this many bytes (0: never)', 'bytes',
                                       *lim.FILE_SIZE_RANGE_BYTES,
                                       read_only=True)
    compression: str = setting('compression', 'chunk compression', choices=COMPRESSIONS,
                               read_only=True)
    discovery_period_s: float = setting('discovery_period', 'time between looks for new '
                                        'topics and publishers', 's',
                                        *lim.DISCOVERY_PERIOD_RANGE_S,
                                        read_only=True)
    queue_depth: int = setting('queue_depth', 'subscription history depth', '',
                               *lim.QUEUE_DEPTH_RANGE,
                               read_only=True)
    max_duration_s: float = setting('max_duration', 'stop after this much wall time (0: '
                                    'never)', 's', *lim.RUN_LENGTH_RANGE_S, read_only=True)
    status_period_s: float = setting('status_period', 'time between progress log lines (0: '
                                     'none)', 's', *lim.STATUS_PERIOD_RANGE_S, read_only=True)
