"""Recover a bag whose writer was killed (SIGKILL, power loss) or whose files are damaged.

Every record of the MCAP data section is read in order; each complete chunk whose CRC checks
is unpacked and its messages rewritten, with their schemas and channels, into a valid MCAP
file (summary, indexes); a truncated tail or a damaged chunk is skipped and counted. Then
``metadata.yaml`` is rebuilt from the valid files, so rosbag2, rosbags and this package read
the bag again.
"""

from __future__ import annotations

import os
import shutil
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from . import metadata as md
from .errors import BagError, BagReadError
from .reader import READ_ERRORS, BagReader, _file_order, _McapFile, _why
from .writer import BagWriter

# A record longer than this in a damaged file is taken for garbage, not allocated.
RECORD_LIMIT = 1 << 30


@dataclass
class FileReport:
    """What recovery found in one MCAP file."""

    path: Path
    status: str  # 'intact', 'recovered' or 'unreadable'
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
            if f.status == 'intact':
                out.append(f'{f.path.name}: intact, {f.messages} messages')
            else:
                out.append(
                    f'{f.path.name}: {f.status}, {f.messages} messages from {f.chunks} complete '
                    f'chunks; skipped {f.bad_chunks} damaged chunks and {f.lost_bytes} bytes '
                    f'of unfinished tail' + (f' ({f.reason})' if f.reason else ''))
        out.append(f'recovered bag {self.bag}: {self.messages} messages in {len(self.files)} '
                   f'file(s)' + ('' if self.metadata_written else ' (metadata.yaml unchanged)'))
        return out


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

    def run(self, path: Path) -> FileReport:
        report = FileReport(path, 'recovered')
        size = path.stat().st_size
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
                        try:
                            inner = breakup_chunk(record, validate_crc=True)
                        except READ_ERRORS as exc:
                            report.bad_chunks += 1
                            report.reason = f'damaged chunk: {_why(exc)}'
                        else:
                            report.chunks += 1
                            for rec in inner:
                                self._record(rec, report)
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
    return True, count, ''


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
    bag_dir = path if path.is_dir() else path.parent

    if out is not None:
        out = Path(out)
        writer = BagWriter(out, chunk_size=1 << 20)
        report = RecoveryReport(out)
        salvage = _Salvage(writer)
        try:
            for file in files:
                report.files.append(salvage.run(file))
        finally:
            writer.close()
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
        writer = BagWriter(tmp_dir, name='recovered', chunk_size=1 << 20)
        try:
            file_report = _Salvage(writer).run(file)
        except BaseException:
            writer.close()
            shutil.rmtree(tmp_dir, ignore_errors=True)
            raise
        writer.close()
        backup = file.with_name(file.name + '.truncated')
        os.replace(file, backup)
        os.replace(writer.files[0], file)
        shutil.rmtree(tmp_dir, ignore_errors=True)
        report.files.append(file_report)
    if path.is_dir() and (report.recovered_files or not (bag_dir / md.METADATA_FILE).exists()):
        rebuild_metadata(bag_dir)
        report.metadata_written = True
    return report
