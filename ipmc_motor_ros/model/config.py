"""Locating and reading the YAML configuration files, with validation helpers.

The YAML files under ``config/`` are the single source of parameter defaults. They are
found, in order: ``$IPMC_MOTOR_CONFIG_DIR``; the installed share directory
(``share/ipmc_motor_ros/config`` next to the package on a colcon or pip install); the
source tree's ``config/`` (running from a clone). No ROS import: the share directory is
located from this file's path, not through ``ament_index_python``.
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path
from typing import Any, Mapping

import yaml

from .errors import ConfigError, excerpt

PACKAGE = 'ipmc_motor_ros'


def config_dir() -> Path:
    """Return the directory holding the package's YAML configuration files."""
    env = os.environ.get('IPMC_MOTOR_CONFIG_DIR')
    if env:
        return Path(env)
    here = Path(__file__).resolve()
    candidates = [here.parents[2] / 'config']  # source tree: <repo>/config
    # installed: <prefix>/lib/pythonX.Y/site-packages/ipmc_motor_ros/model/config.py
    for parent in here.parents:
        candidates.append(parent / 'share' / PACKAGE / 'config')
    candidates.append(Path(sys.prefix) / 'share' / PACKAGE / 'config')
    for cand in candidates:
        if (cand / 'models').is_dir():
            return cand
    raise ConfigError(
        'cannot find the ipmc_motor_ros config directory (looked in: '
        + ', '.join(str(c) for c in candidates[:3]) + ', ...); set IPMC_MOTOR_CONFIG_DIR')


#: The safe YAML loader, libyaml's C parser when PyYAML has it (10x faster).
_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


#: The largest config file read (the shipped ones are a few KB): a bigger one is refused
#: before it is parsed.
MAX_CONFIG_BYTES = 1 << 20

#: The most values (mappings, lists, keys and scalars, counted each time an alias repeats
#: them) a parsed YAML document may hold: the shipped files hold about 100, and a few KB
#: of nested aliases (a "billion laughs") would otherwise expand to billions.
MAX_YAML_VALUES = 100_000


def parse_yaml(stream: Any, where: str) -> Any:
    """Parse one YAML document (text or an open file) with the safe loader, bounded.

    ``yaml.YAMLError`` propagates; a document whose values, with every alias expanded,
    number more than ``MAX_YAML_VALUES`` is a ConfigError naming ``where``. The count
    stops at the bound, so a bomb costs no more than the bound to refuse.
    """
    data = yaml.load(stream, Loader=_LOADER)   # (safe: no Python objects)
    pending, seen = [data], 0
    while pending:
        value = pending.pop()
        seen += 1
        if seen > MAX_YAML_VALUES:
            raise ConfigError(f'{where} expands to more than {MAX_YAML_VALUES} values '
                              '(nested YAML aliases?); refused')
        if isinstance(value, dict):
            pending.extend(value.keys())
            pending.extend(value.values())
        elif isinstance(value, list):
            pending.extend(value)
    return data


def load_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a YAML mapping from ``path``; ConfigError when it cannot be one.

    Missing, a directory, not a regular file (a FIFO or a device is never opened), larger
    than ``MAX_CONFIG_BYTES``, unreadable, not YAML or not a mapping.
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f'config path {p} is a directory, not a YAML file')
    if not p.exists():
        raise ConfigError(f'config file not found: {p}')
    if not p.is_file():
        raise ConfigError(f'config path {p} is not a regular file')
    size = p.stat().st_size
    if size > MAX_CONFIG_BYTES:
        raise ConfigError(f'config file {p} is {size} bytes, more than the '
                          f'{MAX_CONFIG_BYTES} a config file may have')
    try:
        with p.open('r', encoding='utf-8') as fh:
            data = parse_yaml(fh, f'config file {p}')
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f'cannot read config file {p}: {excerpt(str(exc), 200)}') from exc
    if not isinstance(data, dict):
        raise ConfigError(f'config file {p} must hold a mapping, not {type(data).__name__}')
    return data


def require_mapping(data: Mapping[Any, Any], key: Any, where: str) -> Mapping[Any, Any]:
    """Return ``data[key]`` which must be a mapping; ``where`` names the context in errors."""
    if key not in data:
        raise ConfigError(f'{where}: missing key {key!r}')
    value = data[key]
    if not isinstance(value, Mapping):
        raise ConfigError(f'{where}.{key}: expected a mapping, got {type(value).__name__}')
    return value


def require_float(
    data: Mapping[str, Any],
    key: str,
    where: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_inclusive: bool = True,
) -> float:
    """Return ``data[key]`` as a finite float inside [low, high] (or (low, high]).

    A missing key, a non-number (YAML reads ``1e9`` without a dot or sign as a string),
    NaN/inf or a value out of range raises ConfigError naming key, value and range.
    """
    if key not in data:
        raise ConfigError(f'{where}: missing key {key!r}')
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(
            f'{where}.{key}: expected a number, got {excerpt(value)} ({type(value).__name__});'
            ' note YAML reads 1e9 as a string, write 1.0e+9')
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f'{where}.{key}: must be finite, got {excerpt(value)}')
    lo_ok = low is None or (x >= low if low_inclusive else x > low)
    hi_ok = high is None or x <= high
    if not (lo_ok and hi_ok):
        lo = '-inf' if low is None else repr(low)
        hi = 'inf' if high is None else repr(high)
        bracket = '[' if low_inclusive else '('
        raise ConfigError(f'{where}.{key} = {excerpt(value)} is out of range {bracket}{lo}, {hi}]')
    return x


def require_int(
    data: Mapping[str, Any], key: str, where: str, *, low: int | None = None,
    high: int | None = None,
) -> int:
    """Return ``data[key]`` as an int inside [low, high]; otherwise a ConfigError."""
    if key not in data:
        raise ConfigError(f'{where}: missing key {key!r}')
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f'{where}.{key}: expected an integer, got {excerpt(value)}')
    if (low is not None and value < low) or (high is not None and value > high):
        raise ConfigError(f'{where}.{key} = {excerpt(value)} is out of range [{low}, {high}]')
    return value


def reject_unknown(data: Mapping[str, Any], allowed: set[str], where: str) -> None:
    """Raise ConfigError if ``data`` has keys outside ``allowed`` (catches typos)."""
    unknown = sorted(set(data) - allowed, key=repr)      # (keys of any type: YAML's)
    if unknown:
        raise ConfigError(f'{where}: unknown key(s) {excerpt(unknown, 120)}; allowed: '
                          f'{sorted(allowed)}')
