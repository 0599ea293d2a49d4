"""Read rosbag2 MCAP bags (from this recorder, rosbag2 or rosbags): topics and messages.

A bag is a directory with ``metadata.yaml`` and its ``.mcap`` files, a directory of ``.mcap``
files without metadata, or one ``.mcap`` file. Every problem (missing path, not MCAP,
truncated, corrupt, not the ``ros2`` profile) is a :class:`BagReadError` with a one-line
message.
"""

from __future__ import annotations

import heapq
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Schema

from . import metadata as md
from .errors import BagReadError

try:  # the chunk decompressors raise their own errors on corrupt data
    from zstandard import ZstdError
except ImportError:  # pragma: no cover
    ZstdError = McapError  # type: ignore[assignment,misc]

# Everything the mcap library can raise on a damaged file.
READ_ERRORS = (McapError, struct.error, ValueError, EOFError, KeyError, IndexError,
               UnicodeDecodeError, ZstdError, MemoryError, TypeError, OverflowError)

_INDEX = re.compile(r'_(\d+)\.mcap$')


def _file_order(path: Path) -> tuple[int, str]:
    match = _INDEX.search(path.name)
    return (int(match.group(1)) if match else -1, path.name)


def _why(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f'{type(exc).__name__}: {text[0]}' if text else type(exc).__name__


@dataclass
class BagFiles:
    """Where a bag's files are: the directory, the MCAP files, the metadata if any."""

    directory: Path
    files: list[Path]
    metadata: dict[str, Any] | None


def locate_bag(path: Path | str) -> BagFiles:
    """Return the files of the bag at ``path`` (directory or ``.mcap`` file)."""
    path = Path(path)
    if not path.exists():
        raise BagReadError(f'{path}: no such bag directory or file')
    if not (path.is_file() or path.is_dir()):
        raise BagReadError(f'{path}: not a regular file or a directory (a FIFO or a device '
                           'is never opened)')
    if path.is_file():
        return BagFiles(path.parent, [path], None)
    if (path / md.METADATA_FILE).is_file():
        info = md.read_metadata(path)
        files = [path / Path(p).name for p in info['relative_file_paths']]
        odd = [str(f) for f in files if f.exists() and not f.is_file()]
        if odd:
            raise BagReadError(f'{path}: not a regular file: {", ".join(odd)}')
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise BagReadError(f'{path}: metadata.yaml lists missing files: {", ".join(missing)}')
        if not files:
            raise BagReadError(f'{path}: metadata.yaml lists no storage files')
        return BagFiles(path, files, info)
    files = sorted(path.glob('*.mcap'), key=_file_order)
    if not files:
        raise BagReadError(f'{path}: neither metadata.yaml nor .mcap files in this directory')
    odd = [str(f) for f in files if not f.is_file()]
    if odd:
        raise BagReadError(f'{path}: not a regular file: {", ".join(odd)}')
    return BagFiles(path, files, None)


@dataclass
class TopicInfo:
    """One topic of a bag."""

    name: str
    msgtype: str
    message_count: int = 0
    qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_hash: str = ''
    definition: str = ''


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: serialized CDR ``data`` with its times in ns."""

    topic: str
    msgtype: str
    log_time: int
    publish_time: int
    sequence: int
    data: bytes


class _McapFile:
    """One MCAP file of a bag, opened with its summary checked."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            self.stream = path.open('rb')
        except OSError as exc:
            raise BagReadError(f'{path}: cannot open: {exc.strerror or exc}') from None
        try:
            self._open()
        except BagReadError:
            self.stream.close()
            raise
        except READ_ERRORS + (OSError,) as exc:   # (OSError: an offset past any file)
            self.stream.close()
            raise BagReadError(f'{path}: not a valid MCAP file ({_why(exc)}); try: ipmc-motor '
                               'bag recover BAG') from None

    def _open(self) -> None:
        if self.path.stat().st_size == 0:
            raise BagReadError(f'{self.path}: empty file')
        head = self.stream.read(8)
        if head != b'\x89MCAP0\r\n':
            raise BagReadError(f'{self.path}: not an MCAP file (bad magic)')
        self.stream.seek(0)
        self.reader = SeekingReader(self.stream, validate_crcs=True)
        header = self.reader.get_header()
        if header.profile != 'ros2':
            raise BagReadError(f'{self.path}: not a ROS 2 bag (MCAP profile '
                               f'{header.profile!r}, expected ros2)')
        self.library = header.library
        try:
            summary = self.reader.get_summary()
        except READ_ERRORS:
            raise BagReadError(f'{self.path}: truncated or unfinished MCAP file (no valid '
                               'footer); try: ipmc-motor bag recover BAG') from None
        if summary is None:
            raise BagReadError(f'{self.path}: MCAP file has no summary (writer killed?); '
                               'try: ipmc-motor bag recover BAG')
        size = self.path.stat().st_size
        for ci in summary.chunk_indexes:   # (mcap seeks them as they are: check first)
            if not 0 < ci.chunk_start_offset < size or \
                    ci.chunk_start_offset + ci.chunk_length > size:
                raise BagReadError(f'{self.path}: the summary\'s chunk index points past the '
                                   f'file (a chunk at byte {ci.chunk_start_offset} of {size})'
                                   '; try: ipmc-motor bag recover BAG')
        self.summary = summary
        self.schemas: dict[int, Schema] = dict(summary.schemas)
        self.channels: dict[int, Channel] = dict(summary.channels)
        for channel in self.channels.values():
            schema = self.schemas.get(channel.schema_id)
            if channel.message_encoding != 'cdr' or schema is None or \
                    schema.encoding not in ('ros2msg', 'ros2idl'):
                raise BagReadError(
                    f'{self.path}: channel {channel.topic!r} is not a ROS 2 CDR channel '
                    f'(encoding {channel.message_encoding!r})')
        stats = summary.statistics
        self.counts = dict(stats.channel_message_counts) if stats else {}
        self.start_ns = stats.message_start_time if stats else 0
        self.end_ns = stats.message_end_time if stats else 0
        self.message_count = stats.message_count if stats else 0

    def messages(self, topics: set[str] | None, start_ns: int | None,
                 end_ns: int | None) -> Iterator[BagMessage]:
        try:
            for schema, channel, msg in self.reader.iter_messages(
                    topics=list(topics) if topics is not None else None,
                    log_time_order=True,
                    starting_at=start_ns, ending_before=end_ns):
                yield BagMessage(channel.topic, schema.name if schema else '', msg.log_time,
                                 msg.publish_time, msg.sequence, msg.data)
        except READ_ERRORS as exc:
            raise BagReadError(f'{self.path}: corrupt data ({_why(exc)}); try: ipmc-motor bag '
                               'recover BAG') from None

    def close(self) -> None:
        self.stream.close()


class BagReader:
    """Open a bag for reading; ``topics``, ``start_ns``/``end_ns``, ``messages()``."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        located = locate_bag(self.path)
        self.directory = located.directory
        self.metadata = located.metadata
        self._files: list[_McapFile] = []
        try:
            for file in located.files:
                self._files.append(_McapFile(file))
        except BagReadError:
            self.close()
            raise
        self.files = [f.path for f in self._files]
        self.topics: dict[str, TopicInfo] = {}
        for file in self._files:
            for cid, channel in file.channels.items():
                schema = file.schemas[channel.schema_id]
                topic = self.topics.get(channel.topic)
                if topic is None:
                    topic = self.topics[channel.topic] = TopicInfo(
                        channel.topic, schema.name,
                        qos_profiles=md.qos_from_yaml(
                            channel.metadata.get('offered_qos_profiles', '')),
                        type_hash=channel.metadata.get('topic_type_hash', ''),
                        definition=schema.data.decode('utf-8', 'replace'))
                topic.message_count += file.counts.get(cid, 0)
        counted = [f for f in self._files if f.message_count]
        self.message_count = sum(f.message_count for f in self._files)
        self.start_ns = min((f.start_ns for f in counted), default=0)
        self.end_ns = max((f.end_ns for f in counted), default=0)
        self.library = self._files[0].library if self._files else ''

    @property
    def duration_s(self) -> float:
        """Time from the first to the last message (log time), in seconds."""
        return (self.end_ns - self.start_ns) / 1e9

    def file_stats(self) -> list[md.FileRecord]:
        """Return per-file statistics as metadata records."""
        return [md.FileRecord(f.path.name, f.message_count, f.start_ns, f.end_ns)
                for f in self._files]

    def messages(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                 end_ns: int | None = None) -> Iterator[BagMessage]:
        """Yield the messages of ``topics`` (all if None) in log-time order, ``[start, end)``."""
        wanted = set(topics) if topics is not None else None
        iters = [f.messages(wanted, start_ns, end_ns) for f in self._files]
        if len(iters) == 1:
            yield from iters[0]
        else:
            yield from heapq.merge(*iters, key=lambda m: m.log_time)

    def decoded(self, topics: Iterable[str] | None = None, start_ns: int | None = None,
                end_ns: int | None = None) -> Iterator[tuple[BagMessage, Any]]:
        """Yield ``(message, decoded)`` pairs, decoded with mcap_ros2 from the bag's schemas."""
        from mcap_ros2.decoder import DecoderFactory

        factory = DecoderFactory()
        decoders: dict[str, Any] = {}
        for msg in self.messages(topics, start_ns, end_ns):
            decode = decoders.get(msg.msgtype)
            if decode is None:
                info = self.topics[msg.topic]
                schema = Schema(id=len(decoders) + 1, name=msg.msgtype, encoding='ros2msg',
                                data=info.definition.encode())
                try:
                    decode = factory.decoder_for('cdr', schema)
                except Exception as exc:  # noqa: BLE001 (mcap_ros2 raises bare exceptions)
                    raise BagReadError(f'cannot parse the definition of {msg.msgtype} '
                                       f'({_why(exc)})') from None
                if decode is None:
                    raise BagReadError(f'no decoder for {msg.msgtype} on {msg.topic}')
                decoders[msg.msgtype] = decode
            try:
                yield msg, decode(msg.data)
            except Exception as exc:  # noqa: BLE001
                raise BagReadError(f'cannot decode a {msg.msgtype} message on {msg.topic} '
                                   f'({_why(exc)})') from None

    def close(self) -> None:
        """Close every file."""
        for file in self._files:
            file.close()

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
