"""``ipmc-motor bag info``: what a bag holds (files, topics, types, counts, times)."""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

from .reader import BagReader


def _stamp(ns: int) -> str:
    when = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc)
    return f'{when:%Y-%m-%d %H:%M:%S.%f} UTC ({ns / 1e9:.6f})'


def _qos_text(profiles: list[dict]) -> str:
    if not profiles:
        return '-'
    first = profiles[0]
    text = f"{first.get('reliability', '?')}/{first.get('durability', '?')}"
    return text + (f' (+{len(profiles) - 1})' if len(profiles) > 1 else '')


def _size(nbytes: int) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if nbytes < 1024 or unit == 'GiB':
            return f'{nbytes:.0f} {unit}' if unit == 'B' else f'{nbytes:.1f} {unit}'
        nbytes /= 1024
    return ''  # pragma: no cover


def bag_info(path: Path | str) -> dict:
    """Return a bag's description as a dictionary (what ``bag info`` prints).

    ``damage`` lists, per file, the first chunk whose CRC or format fails (every chunk is
    read: a summary that reads is no proof that the data does).
    """
    from .recover import chunks_intact
    with BagReader(path) as bag:
        damage = []
        for f in bag.files:
            ok, why = chunks_intact(f)
            if not ok:
                damage.append(f'{f.name}: {why}')
        return {
            'damage': damage,
            'path': str(bag.path),
            'files': [{'path': str(f), 'size': f.stat().st_size} for f in bag.files],
            'has_metadata': bag.metadata is not None,
            'library': bag.library,
            'message_count': bag.message_count,
            'start_ns': bag.start_ns,
            'end_ns': bag.end_ns,
            'duration_s': bag.duration_s if bag.message_count else 0.0,
            'topics': [
                {'name': t.name, 'type': t.msgtype, 'count': t.message_count,
                 'qos': _qos_text(t.qos_profiles), 'type_hash': t.type_hash}
                for t in sorted(bag.topics.values(), key=lambda t: t.name)
            ],
        }


def format_info(info: dict) -> str:
    """Return the text ``bag info`` prints for ``info`` (from :func:`bag_info`)."""
    size = sum(f['size'] for f in info['files'])
    lines = [
        f"Bag:        {info['path']}",
        f"Files:      {', '.join(Path(f['path']).name for f in info['files'])} ({_size(size)})"
        + ('' if info['has_metadata'] else '  [no metadata.yaml]'),
        f"Writer:     {info['library']}",
        f"Messages:   {info['message_count']}",
        f"Duration:   {info['duration_s']:.3f} s",
    ]
    if info['message_count']:
        lines.append(f"Start:      {_stamp(info['start_ns'])}")
        lines.append(f"End:        {_stamp(info['end_ns'])}")
    lines.append('Integrity:  ' + ('every chunk reads and its CRC checks' if not info['damage']
                                   else 'DAMAGED: ' + '; '.join(info['damage'])
                                   + ' (ipmc-motor bag recover BAG salvages the rest)'))
    lines.append(f"Topics:     {len(info['topics'])}")
    if info['topics']:
        wname = max(len(t['name']) for t in info['topics'])
        wtype = max(len(t['type']) for t in info['topics'])
        wcount = max(len(str(t['count'])) for t in info['topics'])
        for t in info['topics']:
            lines.append(f"  {t['name']:<{wname}}  {t['type']:<{wtype}}  "
                         f"{t['count']:>{wcount}} msgs  {t['qos']}")
    return '\n'.join(lines)
