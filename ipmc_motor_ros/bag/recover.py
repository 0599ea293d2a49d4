"""Recover a bag whose writer was killed (SIGKILL, power loss) or whose files are damaged.

A file is intact only when its summary reads and every chunk's CRC checks. Otherwise each
chunk whose CRC checks is unpacked and its messages rewritten, with their schemas and
channels, into a valid MCAP file (summary, indexes); a damaged chunk or a truncated tail is
skipped and counted. The chunks are found, in order of preference: from the summary's
chunk index (a file whose writer finished; the schemas and channels of the summary stand in
for those of a damaged chunk); by reading the records in order (a killed writer: no
summary); by scanning for chunk records whose CRC checks (a damaged header as well). Then
``metadata.yaml`` is rebuilt from the valid files, so rosbag2, rosbags and this package
read the bag again.
"""

from __future__ import annotations

import os
import shutil
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.data_stream import ReadDataStream
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from . import metadata as md
from .errors import BagError, BagReadError, BagWriteError
from .reader import READ_ERRORS, BagReader, _file_order, _McapFile, _why
from .writer import BagWriter

# A record longer than this in a damaged file is taken for garbage, not allocated.
RECORD_LIMIT = 1 << 30


@dataclass
class FileReport:
    """What recovery found in one MCAP file."""

    path: Path
    status: str  # 'intact', 'copied' (intact, into --out), 'recovered' or 'unreadable'
    messages: int = 0
    chunks: int = 0
    bad_chunks: int = 0
    lost_bytes: int = 0
    reason: str = ''


@dataclass
class RecoveryReport:
    """The outcome of :func:`recover_bag`."""

    bag: Path
    files: list[FileReport] = field(default_factory=list)
    metadata_written: bool = False

    @property
    def messages(self) -> int:
        """Messages in the recovered bag."""
        return sum(f.messages for f in self.files)

    @property
    def recovered_files(self) -> int:
        """Files that had to be rewritten."""
        return sum(f.status == 'recovered' for f in self.files)

    def lines(self) -> list[str]:
        """Human-readable report, one line per file and a total."""
        out = []
        for f in self.files:
            if f.status in ('intact', 'copied'):
                out.append(f'{f.path.name}: intact, {f.messages} messages'
                           + (' copied' if f.status == 'copied' else ''))
            else:
                out.append(
                    f'{f.path.name}: {f.status}, {f.messages} messages from {f.chunks} complete '
                    f'chunks; skipped {f.bad_chunks} damaged chunks and {f.lost_bytes} bytes '
                    f'of unfinished tail' + (f' ({f.reason})' if f.reason else ''))
        out.append(f'recovered bag {self.bag}: {self.messages} messages in {len(self.files)} '
                   f'file(s)' + ('' if self.metadata_written else ' (metadata.yaml unchanged)'))
        return out


_CHUNK_OPCODE = 0x06
_COMPRESSIONS = ('', 'zstd', 'lz4')


@dataclass
class _Summary:
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    chunk_offsets: list[int]


def _summary(path: Path) -> _Summary | None:
    """Return the file's summary (schemas, channels, chunk offsets), or None if unreadable."""
    try:
        with path.open('rb') as stream:
            summary = SeekingReader(stream, record_size_limit=RECORD_LIMIT).get_summary()
    except READ_ERRORS + (OSError,):
        return None
    if summary is None:
        return None
    return _Summary(dict(summary.schemas), dict(summary.channels),
                    sorted(ci.chunk_start_offset for ci in summary.chunk_indexes))


#: The footer record and the closing magic: the last bytes of a finished MCAP file.
_FOOTER_BYTES = 9 + 20 + 8


def _summary_records(path: Path, size: int) -> tuple[dict[int, Schema], dict[int, Channel]]:
    """Return the schemas and channels of the summary the footer points to ({} if none).

    Read without the file's start (its magic or header may be what is damaged): the
    footer's ``summary_start``, then the summary section's records up to the footer.
    """
    import io
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    if size < 8 + _FOOTER_BYTES:
        return schemas, channels
    with path.open('rb') as stream:
        stream.seek(size - _FOOTER_BYTES)
        tail = stream.read(_FOOTER_BYTES)
        if tail[0] != 0x02 or tail[-8:] != b'\x89MCAP0\r\n':
            return schemas, channels
        start = struct.unpack_from('<Q', tail, 9)[0]
        end = size - _FOOTER_BYTES
        if not 8 <= start < end or end - start > RECORD_LIMIT:
            return schemas, channels
        stream.seek(start)
        section = stream.read(end - start)
    try:
        for record in StreamReader(io.BytesIO(section), skip_magic=True,
                                   record_size_limit=RECORD_LIMIT).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
    except READ_ERRORS:
        pass                         # what was read before the damage is kept
    return schemas, channels


def _chunk_at(stream: object, offset: int, size: int) -> Chunk | None:
    """Return the chunk record at ``offset``, or None if there is none that can be one."""
    if not 0 <= offset < size - 9:
        return None
    stream.seek(offset)                                    # type: ignore[attr-defined]
    head = stream.read(9)                                  # type: ignore[attr-defined]
    if len(head) < 9 or head[0] != _CHUNK_OPCODE:
        return None
    length = struct.unpack('<Q', head[1:])[0]
    if not 40 <= length <= min(RECORD_LIMIT, size - offset - 9):
        return None
    try:
        chunk = Chunk.read(ReadDataStream(stream))        # type: ignore[arg-type]
    except READ_ERRORS:
        return None
    if (chunk.compression not in _COMPRESSIONS or chunk.message_start_time
            > chunk.message_end_time or chunk.uncompressed_size > RECORD_LIMIT):
        return None
    return chunk


def _unpack(chunk: Chunk) -> list[object] | None:
    """Return the records of a chunk whose CRC checks, or None."""
    try:
        return list(breakup_chunk(chunk, validate_crc=True))
    except READ_ERRORS:
        return None


#: The window a chunk scan reads at a time: the scan of a file of any size holds this much.
SCAN_BLOCK = 1 << 24


class _OpcodeFinder:
    """The next chunk opcode at or after an offset, read through a window of the file."""

    def __init__(self, stream: object, size: int) -> None:
        self.stream, self.size = stream, size
        self.start, self.buf = 0, b''

    def next(self, pos: int) -> int:
        """Return the offset of the next chunk opcode at or after ``pos``, or -1."""
        opcode = bytes([_CHUNK_OPCODE])
        while pos < self.size:
            if not self.start <= pos < self.start + len(self.buf):
                self.stream.seek(pos)                      # type: ignore[attr-defined]
                self.start, self.buf = pos, self.stream.read(SCAN_BLOCK)  # type: ignore
                if not self.buf:
                    return -1
            i = self.buf.find(opcode, pos - self.start)
            if i != -1:
                return self.start + i
            pos = self.start + len(self.buf)
        return -1


def _scan_chunks(path: Path) -> list[int]:
    """Return the offsets of every chunk record in ``path`` whose CRC checks (a full scan).

    Read through a window of ``SCAN_BLOCK`` bytes: a file of any size costs no more.
    """
    size = path.stat().st_size
    found: list[int] = []
    with path.open('rb') as stream, path.open('rb') as window:
        finder = _OpcodeFinder(window, size)
        i = finder.next(8)
        while i != -1:
            chunk = _chunk_at(stream, i, size)
            if chunk is not None and _unpack(chunk) is not None:
                found.append(i)
                i = finder.next(stream.tell())
            else:
                i = finder.next(i + 1)
    return found


def chunks_intact(path: Path) -> tuple[bool, str]:
    """Return whether every chunk of the file's summary reads and its CRC checks."""
    summary = _summary(path)
    if summary is None:
        return False, 'no readable summary'
    size = path.stat().st_size
    with path.open('rb') as stream:
        for k, offset in enumerate(summary.chunk_offsets):
            chunk = _chunk_at(stream, offset, size)
            if chunk is None or _unpack(chunk) is None:
                return False, f'chunk {k} at byte {offset} is damaged (CRC or format)'
    return True, ''


class _Salvage:
    """Copy every message of every complete chunk of one file into a BagWriter."""

    def __init__(self, writer: BagWriter) -> None:
        self.writer = writer
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.topic_ids: dict[int, int] = {}

    def _record(self, record: object, report: FileReport) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        elif isinstance(record, Channel):
            self.channels[record.id] = record
            self.topic_ids.pop(record.id, None)
        elif isinstance(record, Message):
            tid = self.topic_ids.get(record.channel_id)
            if tid is None:
                tid = self._topic(record.channel_id)
                if tid is None:
                    return
            self.writer.write(tid, record.data, record.log_time, record.publish_time,
                              record.sequence)
            report.messages += 1

    def _topic(self, channel_id: int) -> int | None:
        channel = self.channels.get(channel_id)
        schema = self.schemas.get(channel.schema_id) if channel else None
        if channel is None or schema is None:
            return None
        meta = channel.metadata
        tid = self.writer.add_topic(
            channel.topic, schema.name,
            qos_profiles=md.qos_from_yaml(meta.get('offered_qos_profiles', '')),
            type_hash=meta.get('topic_type_hash', ''),
            definition=schema.data.decode('utf-8', 'replace'))
        self.topic_ids[channel_id] = tid
        return tid

    def _chunk(self, chunk: Chunk | None, report: FileReport) -> None:
        records = None if chunk is None else _unpack(chunk)
        if records is None:
            report.bad_chunks += 1
            report.reason = 'damaged chunk (CRC or format)'
            return
        report.chunks += 1
        for rec in records:
            self._record(rec, report)

    def run(self, path: Path) -> FileReport:
        report = FileReport(path, 'recovered')
        size = path.stat().st_size
        summary = _summary(path)
        if summary is not None and summary.chunk_offsets:
            # a finished file: its chunks by the index, its schemas and channels from the
            # summary (they stand in for those of a damaged chunk)
            self.schemas.update(summary.schemas)
            self.channels.update(summary.channels)
            offsets = summary.chunk_offsets
            if any(not 0 < o < size for o in offsets):
                report.reason = 'the chunk index points past the file: chunks found by a scan'
                offsets = _scan_chunks(path)
            with path.open('rb') as stream:
                for offset in offsets:
                    self._chunk(_chunk_at(stream, offset, size), report)
            return report
        try:
            return self._stream(path, report, size)
        except BagReadError:
            if not self._header_damaged(path):
                raise
        # a damaged header and no summary: every chunk whose CRC checks, found by a scan;
        # the summary's schemas and channels, if its footer still leads to them
        report = FileReport(path, 'recovered', reason='damaged header: chunks found by a scan')
        schemas, channels = _summary_records(path, size)
        self.schemas.update(schemas)
        self.channels.update(channels)
        offsets = _scan_chunks(path)
        if not offsets:
            raise BagReadError(f'{path}: not a readable MCAP file (no intact chunk found)')
        with path.open('rb') as stream:
            for offset in offsets:
                self._chunk(_chunk_at(stream, offset, size), report)
        return report

    @staticmethod
    def _header_damaged(path: Path) -> bool:
        """Whether ``path`` looks like an MCAP file whose start is damaged (not another file)."""
        with path.open('rb') as stream:
            head = stream.read(1 << 16)
        return head.find(bytes([_CHUNK_OPCODE])) != -1 and (
            head.startswith(b'\x89MCAP') or b'ros2' in head[:64] or _scan_chunks(path) != [])

    def _stream(self, path: Path, report: FileReport, size: int) -> FileReport:
        """Read the records in order (a file without a summary: its writer was killed)."""
        with path.open('rb') as stream:
            reader = StreamReader(stream, emit_chunks=True, record_size_limit=RECORD_LIMIT)
            good_end = 8
            try:
                for record in reader.records:
                    if isinstance(record, Header):
                        if record.profile != 'ros2':
                            raise BagReadError(f'{path}: not a ROS 2 bag (MCAP profile '
                                               f'{record.profile!r}, expected ros2)')
                    elif isinstance(record, Chunk):
                        self._chunk(record, report)
                    elif isinstance(record, (DataEnd, Footer)):
                        good_end = size
                        break
                    else:
                        self._record(record, report)
                    good_end = stream.tell()
            except BagError:
                raise
            except READ_ERRORS + (struct.error,) as exc:
                if good_end <= 8 and report.messages == 0 and not self.schemas:
                    raise BagReadError(f'{path}: not a readable MCAP file ({_why(exc)})') \
                        from None
                report.reason = report.reason or f'truncated: {_why(exc)}'
            report.lost_bytes = max(0, size - good_end)
        return report


def _is_intact(path: Path) -> tuple[bool, int, str]:
    try:
        file = _McapFile(path)
    except BagReadError as exc:
        return False, 0, str(exc)
    count = file.message_count
    file.close()
    ok, why = chunks_intact(path)        # a summary that reads is not enough: the CRCs
    return ok, count, why


def rebuild_metadata(bag_dir: Path) -> Path:
    """Write ``metadata.yaml`` of ``bag_dir`` from the summaries of its (valid) MCAP files."""
    meta_path = bag_dir / md.METADATA_FILE
    if meta_path.exists():
        meta_path.unlink()
    with BagReader(bag_dir) as reader:
        topics = [md.TopicRecord(t.name, t.msgtype, t.qos_profiles, t.type_hash,
                                 message_count=t.message_count) for t in reader.topics.values()]
        meta = md.build_metadata(topics, reader.file_stats(),
                                 ros_distro=os.environ.get('ROS_DISTRO') or 'jazzy')
    return md.write_metadata(bag_dir, meta)


def recover_bag(path: Path | str, out: Path | str | None = None) -> RecoveryReport:
    """Recover the bag at ``path``; write it to ``out`` (a new directory) or in place.

    In place, each damaged file ``X.mcap`` is kept as ``X.mcap.truncated`` and replaced by its
    recovered version; intact files are left alone; ``metadata.yaml`` is rebuilt.
    """
    path = Path(path)
    if path.is_dir() and not any(path.glob('*.mcap')):
        raise BagReadError(f'{path}: no .mcap files to recover')
    if not path.exists():
        raise BagReadError(f'{path}: no such bag directory or file')
    files = [path] if path.is_file() else sorted(path.glob('*.mcap'), key=_file_order)
    odd = [str(f) for f in files if not f.is_file()] if path.is_dir() else (
        [] if path.is_file() else [str(path)])
    if odd:
        raise BagReadError(f'not a regular file: {", ".join(odd)} (a FIFO or a device is '
                           'never opened)')
    bag_dir = path if path.is_dir() else path.parent

    if out is not None:
        out = Path(out)
        created = not out.exists()
        writer = BagWriter(out, chunk_size=1 << 20)
        report = RecoveryReport(out)
        salvage = _Salvage(writer)
        try:
            try:
                for file in files:
                    intact = _is_intact(file)[0]
                    file_report = salvage.run(file)
                    if intact and not (file_report.bad_chunks or file_report.lost_bytes):
                        file_report.status = 'copied'
                    report.files.append(file_report)
            finally:
                result = writer.close()
            if result.errors:
                raise BagWriteError(f'cannot write the recovered bag {out}: {result.errors[0]}')
        except (BagError, OSError) as exc:   # (a full disk: no half-written bag left)
            if created:
                shutil.rmtree(out, ignore_errors=True)
            if isinstance(exc, OSError):
                raise BagWriteError(f'cannot write the recovered bag {out}: '
                                    f'{exc.strerror or exc}') from None
            raise
        report.metadata_written = True
        return report

    report = RecoveryReport(bag_dir)
    for file in files:
        intact, count, _ = _is_intact(file)
        if intact:
            report.files.append(FileReport(file, 'intact', messages=count))
            continue
        tmp_dir = bag_dir / f'.recover-{file.stem}'
        if tmp_dir.exists():
            shutil.rmtree(tmp_dir)
        try:
            writer = BagWriter(tmp_dir, name='recovered', chunk_size=1 << 20)
            try:
                file_report = _Salvage(writer).run(file)
            finally:
                writer.close()
            backup = file.with_name(file.name + '.truncated')
            os.replace(file, backup)
            try:
                os.replace(writer.files[0], file)
            except OSError:
                os.replace(backup, file)   # the damaged file back where it was
                raise
        except OSError as exc:           # a disk full, a read-only directory
            raise BagWriteError(f'cannot recover {file} in place: '
                                f'{exc.strerror or exc}') from None
        finally:                         # no .recover-* left behind, on any path
            shutil.rmtree(tmp_dir, ignore_errors=True)
        report.files.append(file_report)
    if path.is_dir() and (report.recovered_files or not _metadata_matches(bag_dir, files)):
        rebuild_metadata(bag_dir)
        report.metadata_written = True
    return report


def _metadata_matches(bag_dir: Path, files: list[Path]) -> bool:
    """Whether the bag's metadata.yaml reads and lists exactly its .mcap files.

    A malformed one, or one listing a missing or odd file (``/dev/zero``, ``..``), is
    rebuilt from the files there are.
    """
    if not (bag_dir / md.METADATA_FILE).exists():
        return False
    try:
        listed = md.read_metadata(bag_dir)['relative_file_paths']
    except BagReadError:
        return False
    return (isinstance(listed, list) and all(isinstance(x, str) for x in listed)
            and sorted(listed) == sorted(f.name for f in files))
