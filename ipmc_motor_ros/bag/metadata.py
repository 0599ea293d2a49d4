"""rosbag2 ``metadata.yaml`` (version 9) and the QoS profile dictionaries it carries.

QoS profiles are plain dictionaries in the rosbag2 version 9 layout (``history``, ``depth``,
``reliability``, ``durability``, ``deadline``/``lifespan``/``liveliness_lease_duration`` as
``{sec, nsec}``, ``liveliness``, ``avoid_ros_namespace_conventions``), policy values as lower
case names. The MCAP channel metadata carries them as a YAML string under
``offered_qos_profiles``; ``metadata.yaml`` carries them as a YAML list.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ..model.config import parse_yaml
from ..model.errors import ConfigError, excerpt
from .errors import BagReadError, BagWriteError

METADATA_FILE = 'metadata.yaml'
METADATA_VERSION = 9
STORAGE_ID = 'mcap'

# rmw's "infinite" duration as rosbag2 writes it (RMW_DURATION_INFINITE = 2**63 - 1 ns).
INFINITE_NS = 2**63 - 1


def duration_dict(ns: int) -> dict[str, int]:
    """Return ``{sec, nsec}`` of a duration in nanoseconds."""
    ns = max(0, int(ns))
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def duration_ns(value: Any) -> int:
    """Return nanoseconds of a ``{sec, nsec}`` dictionary (missing or bad -> infinite)."""
    try:
        return int(value['sec']) * 1_000_000_000 + int(value['nsec'])
    except (KeyError, TypeError, ValueError):
        return INFINITE_NS


def qos_profile(*, history: str = 'keep_last', depth: int = 10, reliability: str = 'reliable',
                durability: str = 'volatile', deadline_ns: int = INFINITE_NS,
                lifespan_ns: int = INFINITE_NS, liveliness: str = 'automatic',
                liveliness_lease_ns: int = INFINITE_NS,
                avoid_ros_namespace_conventions: bool = False) -> dict[str, Any]:
    """Return one QoS profile dictionary in the rosbag2 version 9 layout."""
    return {
        'history': history,
        'depth': int(depth),
        'reliability': reliability,
        'durability': durability,
        'deadline': duration_dict(deadline_ns),
        'lifespan': duration_dict(lifespan_ns),
        'liveliness': liveliness,
        'liveliness_lease_duration': duration_dict(liveliness_lease_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def qos_to_yaml(profiles: list[dict[str, Any]]) -> str:
    """Return the ``offered_qos_profiles`` YAML string of MCAP channel metadata."""
    if not profiles:
        return ''
    return yaml.safe_dump(list(profiles), sort_keys=False, default_flow_style=False).strip()


def qos_from_yaml(text: str | list | None) -> list[dict[str, Any]]:
    """Parse ``offered_qos_profiles`` (a YAML string or an already parsed list)."""
    if not text:
        return []
    if isinstance(text, list):
        return text
    try:
        value = parse_yaml(text, 'offered_qos_profiles')
    except yaml.YAMLError as exc:
        raise BagReadError('offered_qos_profiles is not valid YAML: '
                           f'{excerpt(str(exc))}') from None
    except ConfigError as exc:
        raise BagReadError(str(exc)) from None
    return value if isinstance(value, list) else []


@dataclass
class TopicRecord:
    """One topic of a bag and its running statistics."""

    name: str
    msgtype: str
    qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_hash: str = ''
    serialization_format: str = 'cdr'
    message_count: int = 0


@dataclass
class FileRecord:
    """One storage file of a bag and its statistics."""

    path: str
    message_count: int = 0
    start_ns: int = 0
    end_ns: int = 0

    def add(self, log_time: int) -> None:
        """Account one message logged at ``log_time``."""
        if self.message_count == 0 or log_time < self.start_ns:
            self.start_ns = log_time
        if self.message_count == 0 or log_time > self.end_ns:
            self.end_ns = log_time
        self.message_count += 1


def build_metadata(topics: list[TopicRecord], files: list[FileRecord], *,
                   ros_distro: str = 'jazzy',
                   custom_data: dict[str, str] | None = None) -> dict[str, Any]:
    """Return the ``metadata.yaml`` content (rosbag2 version 9) of a bag."""
    counted = [f for f in files if f.message_count]
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.end_ns for f in counted), default=0)
    info = {
        'version': METADATA_VERSION,
        'storage_identifier': STORAGE_ID,
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.message_count for f in files),
        'topics_with_message_count': [
            {
                'topic_metadata': {
                    'name': t.name,
                    'type': t.msgtype,
                    'serialization_format': t.serialization_format,
                    'offered_qos_profiles': list(t.qos_profiles),
                    'type_description_hash': t.type_hash,
                },
                'message_count': t.message_count,
            }
            for t in topics
        ],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [f.path for f in files],
        'files': [
            {
                'path': f.path,
                'starting_time': {'nanoseconds_since_epoch': f.start_ns},
                'duration': {'nanoseconds': f.end_ns - f.start_ns},
                'message_count': f.message_count,
            }
            for f in files
        ],
        'custom_data': dict(custom_data or {}),
        'ros_distro': ros_distro,
    }
    return {'rosbag2_bagfile_information': info}


def dump_metadata(metadata: dict[str, Any]) -> str:
    """Return ``metadata`` as YAML text in the key order rosbag2 uses."""
    return yaml.safe_dump(metadata, sort_keys=False, default_flow_style=False)


def write_metadata(bag_dir: Path | str, metadata: dict[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (temporary file, then rename); return its path."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_suffix('.yaml.tmp')
    try:
        tmp.write_text(dump_metadata(metadata), encoding='utf-8')
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink()                 # (a disk full leaves no temporary file behind)
        except OSError:
            pass
        raise BagWriteError(f'cannot write {path}: {exc.strerror or exc}') from None
    return path


#: A metadata.yaml larger than this is not one (a bag's is a few KB).
MAX_METADATA_BYTES = 1 << 22


def read_metadata(bag_dir: Path | str) -> dict[str, Any]:
    """Read and check ``metadata.yaml``; return its ``rosbag2_bagfile_information`` mapping."""
    path = Path(bag_dir) / METADATA_FILE
    if path.exists() and not path.is_file():
        raise BagReadError(f'{path} is not a regular file')
    if path.exists() and path.stat().st_size > MAX_METADATA_BYTES:
        raise BagReadError(f'{path} is {path.stat().st_size} bytes: not a metadata file')
    try:
        doc = parse_yaml(path.read_text(encoding='utf-8'), str(path))
    except ConfigError as exc:
        raise BagReadError(str(exc)) from None
    except OSError as exc:
        raise BagReadError(f'cannot read {path}: {exc.strerror or exc}') from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BagReadError(f'{path} is not valid YAML: {first}') from None
    info = doc.get('rosbag2_bagfile_information') if isinstance(doc, dict) else None
    if not isinstance(info, dict):
        raise BagReadError(f'{path} has no rosbag2_bagfile_information mapping')
    for key in ('version', 'storage_identifier', 'relative_file_paths'):
        if key not in info:
            raise BagReadError(f'{path} lacks the key {key!r}')
    if info['storage_identifier'] != STORAGE_ID:
        raise BagReadError(f'{path}: storage {excerpt(info["storage_identifier"])} is not '
                           'supported (only mcap)')
    files = info['relative_file_paths']
    if not isinstance(files, list) or not all(isinstance(f, str) and f for f in files):
        raise BagReadError(f'{path}: relative_file_paths must be a list of file names, got '
                           f'{excerpt(files)}')
    mode = info.get('compression_mode')
    if mode is not None and not isinstance(mode, str):
        raise BagReadError(f'{path}: compression_mode must be a string, got {excerpt(mode)}')
    if (mode or '').lower() not in ('', 'none'):
        raise BagReadError(f'{path}: compressed bags ({excerpt(mode)}) are not supported')
    for key in ('topics_with_message_count', 'files'):
        if key in info and info[key] is not None and not isinstance(info[key], list):
            raise BagReadError(f'{path}: {key} must be a list, got {excerpt(info[key])}')
    return info
