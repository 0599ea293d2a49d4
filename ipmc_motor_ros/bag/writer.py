"""A rosbag2-compatible MCAP bag writer (ROS-free: it takes serialized CDR bytes).

The bag is a directory with ``metadata.yaml`` (rosbag2 version 9) and ``<name>_0.mcap``
(``_1``, ``_2`` ... when size-based splitting is on). Each MCAP file has profile ``ros2``,
``ros2msg`` schemas with the full concatenated definitions, ``cdr`` channels whose metadata
holds ``offered_qos_profiles`` (YAML), ``topic_type_hash`` and ``topic_type``, zstd chunks with
message indexes, and a summary (schemas, channels, statistics, chunk and metadata indexes).

Every finished chunk goes straight to the operating system (the stream is unbuffered), so a
SIGKILL loses at most the chunk being filled: at most ``chunk_size`` bytes or ``chunk_interval``
seconds of data. :func:`ipmc_motor_ros.bag.recover.recover_bag` rebuilds the rest.
"""

from __future__ import annotations

import errno
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from mcap.writer import CompressionType, IndexType, Writer

from . import metadata as md
from .errors import BagWriteError, MessageDefinitionError
from .msgdefs import message_definition, normalize_type

LIBRARY = 'ipmc_motor_ros'
DEFAULT_CHUNK_SIZE = 256 * 1024
# The summary indexes written: never the (empty) attachment index, whose summary offset an
# empty group would still get in mcap 1.6.0 (``pymcap-cli doctor`` flags it).
INDEX_TYPES = IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA


class _DirectFile:
    """An unbuffered binary output file: every ``write`` reaches the OS at once."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data: bytes | memoryview) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def fsync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


@dataclass
class WrittenBag:
    """What a finished bag holds (as returned by :meth:`BagWriter.close`)."""

    path: Path
    files: list[Path]
    message_count: int
    topics: dict[str, int]
    start_ns: int
    end_ns: int
    errors: list[str] = field(default_factory=list)

    @property
    def duration_s(self) -> float:
        """Time between the first and the last message, in seconds."""
        return (self.end_ns - self.start_ns) / 1e9 if self.message_count else 0.0


def _oserror(what: str, exc: OSError) -> BagWriteError:
    hint = ' (disk full)' if exc.errno in (errno.ENOSPC, errno.EDQUOT) else ''
    return BagWriteError(f'{what}: {exc.strerror or exc}{hint}')


_INCOMPLETE = ('; the file ends in an incomplete record: every complete chunk is kept, '
               '`ipmc-motor bag recover {path}` rewrites them into a valid bag')


#: The chunk compressions a bag can have ('none': uncompressed chunks).
COMPRESSIONS = ('zstd', 'lz4', 'none')


class BagWriter:
    """Write serialized messages to a new rosbag2 (MCAP) bag directory.

    ``add_topic`` registers a topic (type, offered QoS) and returns its id; ``write`` adds one
    message (raw CDR bytes with log and publish times in ns); ``close`` finishes the MCAP
    file(s) and writes ``metadata.yaml``. Also a context manager.
    """

    def __init__(self, path: Path | str, *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 compression: str = 'zstd', chunk_interval: float = 1.0,
                 max_file_size: int = 0, ros_distro: str | None = None,
                 definition_lookup: Callable[[str], str] | None = None,
                 custom_data: dict[str, str] | None = None, name: str | None = None,
                 exist_ok: bool = False) -> None:
        self.path = Path(path)
        self.name = name or self.path.name
        self._exist_ok = exist_ok
        if compression not in COMPRESSIONS + ('',):
            raise BagWriteError(f'unknown compression {compression!r} (zstd, lz4 or none)')
        if chunk_size < 1024:
            raise BagWriteError(f'chunk_size {chunk_size} is too small (>= 1024 bytes)')
        self.chunk_size = int(chunk_size)
        self.compression = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}.get(
            compression, CompressionType.NONE)
        self.chunk_interval = float(chunk_interval)
        self.max_file_size = int(max_file_size)
        self.ros_distro = ros_distro or os.environ.get('ROS_DISTRO') or 'jazzy'
        self.custom_data = dict(custom_data or {})
        self._lookup = definition_lookup or message_definition
        self._topics: list[md.TopicRecord] = []
        self._by_name: dict[str, int] = {}
        self._definitions: dict[str, str] = {}
        self._files: list[md.FileRecord] = []
        self._stream: _DirectFile | None = None
        self._mcap: Writer | None = None
        self._channel_of: list[int] = []
        self._file_record: md.FileRecord | None = None
        self._last_chunk = time.monotonic()
        self._chunks_seen = 0
        self._closed = False
        self._open_dir()
        self._open_file()

    # -- files ---------------------------------------------------------------------------
    def _open_dir(self) -> None:
        if self.path.exists() and not self.path.is_dir():
            raise BagWriteError(f'output {self.path} exists and is not a directory')
        if self.path.exists() and not self._exist_ok and any(self.path.iterdir()):
            raise BagWriteError(f'output {self.path} already exists; choose a new bag directory')
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise _oserror(f'cannot create bag directory {self.path}', exc) from None
        if not os.access(self.path, os.W_OK):
            raise BagWriteError(f'bag directory {self.path} is not writable')

    def _open_file(self) -> None:
        name = f'{self.name}_{len(self._files)}.mcap'
        if (self.path / name).exists():
            raise BagWriteError(f'{self.path / name} already exists')
        try:
            self._stream = _DirectFile(self.path / name)
            self._mcap = Writer(self._stream, chunk_size=self.chunk_size,
                                compression=self.compression, index_types=INDEX_TYPES)
            self._mcap.start(profile='ros2', library=LIBRARY)
        except OSError as exc:
            raise _oserror(f'cannot create {self.path / name}', exc) from None
        self._file_record = md.FileRecord(name)
        self._files.append(self._file_record)
        self._schema_ids: dict[str, int] = {}
        self._channel_of = [0] * len(self._topics)
        self._last_chunk = time.monotonic()

    def _channel(self, topic_id: int) -> int:
        """Return the channel id of ``topic_id`` in the current file, registering it once."""
        assert self._mcap is not None
        topic = self._topics[topic_id]
        schema_id = self._schema_ids.get(topic.msgtype)
        if schema_id is None:
            schema_id = self._mcap.register_schema(
                name=topic.msgtype, encoding='ros2msg',
                data=self._definitions[topic.msgtype].encode())
            self._schema_ids[topic.msgtype] = schema_id
        meta = {'offered_qos_profiles': md.qos_to_yaml(topic.qos_profiles),
                'topic_type_hash': topic.type_hash, 'topic_type': topic.msgtype}
        channel = self._mcap.register_channel(topic=topic.name, message_encoding='cdr',
                                              schema_id=schema_id, metadata=meta)
        self._channel_of[topic_id] = channel
        return channel

    def _failed(self, exc: OSError) -> BagWriteError:
        """Stop writing after a failed write: nothing more goes into the damaged file.

        A partly written record is in the file now; finishing it (summary, footer) would make
        a file whose index points past garbage, so it is closed as it is, truncated, and the
        error says how to recover it.
        """
        err = _oserror(f'cannot write {self.files[-1]}', exc)
        self._mcap = None
        if self._stream is not None:
            self._stream.close()
        return BagWriteError(str(err) + _INCOMPLETE.format(path=self.path))

    def _finish_file(self) -> None:
        assert self._mcap is not None and self._stream is not None
        try:
            self._mcap.add_metadata('rosbag2', {
                'serialized_metadata': md.dump_metadata(self._metadata()),
                'ROS_DISTRO': self.ros_distro})
            self._mcap.finish()
            self._stream.fsync()
        finally:
            self._stream.close()

    # -- public API ----------------------------------------------------------------------
    @property
    def files(self) -> list[Path]:
        """Storage files written so far (the last one may still be open)."""
        return [self.path / f.path for f in self._files]

    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(f.message_count for f in self._files)

    def topic_counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return {t.name: t.message_count for t in self._topics}

    def add_topic(self, name: str, msgtype: str, *,
                  qos_profiles: list[dict[str, Any]] | None = None, type_hash: str = '',
                  definition: str | None = None) -> int:
        """Register a topic and return its id (for :meth:`write`).

        ``msgtype`` is ``pkg/msg/Type``; ``definition`` the full ``ros2msg`` text (looked up
        from the installed ``.msg`` files when omitted). A topic name can only be added once.
        """
        if self._closed:
            raise BagWriteError('bag is closed')
        msgtype = normalize_type(msgtype)
        if name in self._by_name:
            known = self._topics[self._by_name[name]].msgtype
            if known != msgtype:
                raise BagWriteError(f'topic {name} already recorded as {known}, not {msgtype}')
            return self._by_name[name]
        if msgtype not in self._definitions:
            text = definition if definition is not None else self._lookup(msgtype)
            if not text:
                raise MessageDefinitionError(f'empty message definition for {msgtype}')
            self._definitions[msgtype] = text
        self._topics.append(md.TopicRecord(name, msgtype, list(qos_profiles or []), type_hash))
        self._channel_of.append(0)
        self._by_name[name] = len(self._topics) - 1
        return len(self._topics) - 1

    def write(self, topic_id: int, data: bytes, log_time: int, publish_time: int,
              sequence: int = 0) -> None:
        """Add one serialized message (CDR bytes; times in ns since the epoch)."""
        mcap = self._mcap
        if mcap is None:
            raise BagWriteError('bag is closed')
        channel = self._channel_of[topic_id] or self._channel(topic_id)
        try:
            mcap.add_message(channel, log_time, data, publish_time, sequence)
        except OSError as exc:
            raise self._failed(exc) from None
        self._topics[topic_id].message_count += 1
        self._file_record.add(log_time)
        if self.max_file_size and self._stream.tell() >= self.max_file_size:
            self.split()

    def flush_due(self, now: float | None = None) -> bool:
        """Close the current chunk if it is older than ``chunk_interval``; say if it did.

        Called periodically by the recorder so that a slow recording is also on disk within
        about ``chunk_interval`` seconds (the library otherwise closes chunks by size only).
        """
        if self._mcap is None or self.chunk_interval <= 0:
            return False
        now = time.monotonic() if now is None else now
        pos = self._stream.tell()
        if pos != self._chunks_seen:  # a chunk was written by size since the last call
            self._chunks_seen = pos
            self._last_chunk = now
            return False
        if now - self._last_chunk < self.chunk_interval:
            return False
        finalize = getattr(self._mcap, '_Writer__finalize_chunk', None)
        self._last_chunk = now
        if finalize is None:
            return False
        try:
            finalize()
        except OSError as exc:
            raise self._failed(exc) from None
        self._chunks_seen = self._stream.tell()
        return self._chunks_seen != pos

    def split(self) -> None:
        """Finish the current file and continue in the next ``_<n>.mcap``."""
        try:
            self._finish_file()
            self._open_file()
        except OSError as exc:
            self._mcap = None
            raise _oserror(f'cannot split bag {self.path}', exc) from None

    def _metadata(self) -> dict[str, Any]:
        return md.build_metadata(self._topics, self._files, ros_distro=self.ros_distro,
                                 custom_data=self.custom_data)

    def close(self) -> WrittenBag:
        """Finish the MCAP file and write ``metadata.yaml``; safe to call twice."""
        errors: list[str] = []
        if not self._closed:
            self._closed = True
            if self._mcap is not None:
                try:
                    self._finish_file()
                except OSError as exc:
                    errors.append(str(_oserror(f'cannot finish {self.files[-1]}', exc)))
                self._mcap = None
            try:
                md.write_metadata(self.path, self._metadata())
            except BagWriteError as exc:
                errors.append(str(exc))
        counted = [f for f in self._files if f.message_count]
        return WrittenBag(
            path=self.path, files=self.files, message_count=self.message_count,
            topics=self.topic_counts(),
            start_ns=min((f.start_ns for f in counted), default=0),
            end_ns=max((f.end_ns for f in counted), default=0), errors=errors)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
