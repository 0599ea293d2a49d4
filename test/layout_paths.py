"""Resolve the shipped layout's message paths (``/topic.field[index]``) in messages.

For the checks that a live run and a bag fill the layout's panels alike: a path resolves
in a JSON dict (the live view) or in a deserialised ROS message (rosbags, from a bag).
"""

from __future__ import annotations

import re
from typing import Any

_PATH = re.compile(r'^(/[A-Za-z0-9_/]+)\.([A-Za-z_]+)\[(\d+)\]$')


def split(path: str) -> tuple[str, str, int]:
    """Return (topic, field, index) of a ``/topic.field[index]`` path."""
    m = _PATH.match(path)
    assert m, f'unexpected message path {path!r}'
    return m[1], m[2], int(m[3])


def resolve(message: Any, path: str) -> float:
    """Return the number the path reads in ``message`` (a dict or a message object)."""
    _, field, index = split(path)
    values = message[field] if isinstance(message, dict) else getattr(message, field)
    value = float(values[index])
    return value
