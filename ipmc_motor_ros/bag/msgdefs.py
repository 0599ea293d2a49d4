"""Full ROS 2 message definitions (``ros2msg`` schema text) built from installed ``.msg`` files.

A ``ros2msg`` schema carries the root definition followed by every type it uses, each after a
line of 80 ``=`` and ``MSG: pkg/Type``, the format rosbag2 writes and mcap_ros2 / rosbags
parse. The ``.msg`` files are looked up in ``<prefix>/share/<pkg>/msg/<Type>.msg`` for every
prefix of ``AMENT_PREFIX_PATH`` (a ROS install or a venv with the PyPI ROS wheels).
"""

from __future__ import annotations

import importlib.util
import os
import re
import sys
from pathlib import Path
from typing import Iterable

from .errors import MessageDefinitionError

SEPARATOR = '=' * 80

# Primitive field types of ROS 2 .msg files (and the ROS 1 aliases rosidl still accepts).
BUILTIN_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
})

_ARRAY_SUFFIX = re.compile(r'\[[^\]]*\]$')
_BOUNDED_STRING = re.compile(r'^(w?string)<=\d+$')


def normalize_type(name: str) -> str:
    """Return ``pkg/msg/Type`` for ``pkg/Type`` or ``pkg/msg/Type``; raise on anything else."""
    parts = name.strip().split('/')
    if len(parts) == 2 and all(parts):
        return f'{parts[0]}/msg/{parts[1]}'
    if len(parts) == 3 and parts[1] == 'msg' and parts[0] and parts[2]:
        return name.strip()
    raise MessageDefinitionError(
        f'not a ROS 2 message type name: {name!r} (expected pkg/msg/Type)')


def _short(full: str) -> str:
    pkg, _, typ = full.split('/')
    return f'{pkg}/{typ}'


def default_search_path() -> list[Path]:
    """Return the ``share`` directories holding message definitions.

    Those of every prefix of ``AMENT_PREFIX_PATH``, then (for an environment that does not
    set it, as the PyPI ROS wheels do not) the prefix of this Python and the prefix the
    installed message packages came with (``<prefix>/lib/pythonX.Y/site-packages/std_msgs``
    has its ``.msg`` files in ``<prefix>/share/std_msgs/msg``).
    """
    prefixes = [Path(p) for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                if p]
    prefixes.append(Path(sys.prefix))
    spec = importlib.util.find_spec('std_msgs')
    if spec is not None and spec.origin:
        site = Path(spec.origin).resolve().parents[1]          # .../site-packages
        if site.parent.name.startswith('python') and site.parent.parent.name == 'lib':
            prefixes.append(site.parents[2])
    out: list[Path] = []
    for p in prefixes:
        share = p / 'share'
        if share not in out:
            out.append(share)
    return out


def field_types(text: str, package: str) -> list[str]:
    """Return the non-builtin field types (``pkg/msg/Type``) a ``.msg`` text refers to."""
    found: list[str] = []
    for raw in text.splitlines():
        line = raw.split('#', 1)[0].strip()
        if not line:
            continue
        parts = line.split()
        if len(parts) < 2:
            raise MessageDefinitionError(f'cannot parse line {raw.strip()!r} of a {package} msg')
        ftype = _ARRAY_SUFFIX.sub('', parts[0])
        if '=' in parts[1] or (len(parts) > 2 and parts[2].startswith('=')):
            continue  # a constant: always a primitive type
        if ftype in BUILTIN_TYPES or _BOUNDED_STRING.match(ftype):
            continue
        if ftype == 'Header':
            ftype = 'std_msgs/Header'
        elif '/' not in ftype:
            ftype = f'{package}/{ftype}'
        full = normalize_type(ftype)
        if full not in found:
            found.append(full)
    return found


class DefinitionResolver:
    """Find ``.msg`` files and build concatenated definitions, caching both."""

    def __init__(self, search_path: Iterable[Path | str] | None = None) -> None:
        self.search_path = [Path(p) for p in (search_path if search_path is not None
                                              else default_search_path())]
        self._texts: dict[str, str] = {}
        self._full: dict[str, str] = {}

    def msg_text(self, msgtype: str) -> str:
        """Return the text of the ``.msg`` file of ``msgtype`` (``pkg/msg/Type``)."""
        full = normalize_type(msgtype)
        if full not in self._texts:
            pkg, _, typ = full.split('/')
            for share in self.search_path:
                path = share / pkg / 'msg' / f'{typ}.msg'
                if path.is_file():
                    self._texts[full] = path.read_text(encoding='utf-8')
                    break
            else:
                where = ', '.join(str(p) for p in self.search_path) or '(AMENT_PREFIX_PATH unset)'
                raise MessageDefinitionError(
                    f'no message definition {pkg}/msg/{typ}.msg under {where}')
        return self._texts[full]

    def dependencies(self, msgtype: str) -> list[str]:
        """Return every type ``msgtype`` uses, depth first, each once, itself excluded."""
        root = normalize_type(msgtype)
        order: list[str] = []
        stack: list[str] = []

        def visit(name: str) -> None:
            if name in stack:
                raise MessageDefinitionError(f'recursive message definition: {name}')
            stack.append(name)
            for dep in field_types(self.msg_text(name), name.split('/')[0]):
                if dep != root and dep not in order:
                    visit(dep)
                    if dep not in order:
                        order.append(dep)
            stack.pop()

        visit(root)
        return order

    def definition(self, msgtype: str) -> str:
        """Return the full ``ros2msg`` definition of ``msgtype``: root text, then dependencies."""
        full = normalize_type(msgtype)
        if full not in self._full:
            parts = [self.msg_text(full).rstrip('\n')]
            for dep in self.dependencies(full):
                parts.append(f'{SEPARATOR}\nMSG: {_short(dep)}\n{self.msg_text(dep).rstrip()}')
            self._full[full] = '\n'.join(parts) + '\n'
        return self._full[full]


_DEFAULT: DefinitionResolver | None = None


def message_definition(msgtype: str) -> str:
    """Return the full definition of ``msgtype`` from the default search path (cached)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = DefinitionResolver()
    return _DEFAULT.definition(msgtype)
