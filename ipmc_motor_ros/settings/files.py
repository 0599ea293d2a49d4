"""The nodes' parameter files, read as rcl reads them; ROS-free.

The shipped ``config/<node>.yaml`` holds the defaults of every parameter the motor model
does not give (``ros/params.py`` and the settings classes' ``shipped_defaults``); a user's
``--params-file`` is read here only where the package itself must know a value before a
node starts (the launch file's helpers, ``ros/launch_args.py``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..model.config import config_dir, load_yaml
from ..model.errors import ConfigError
from .spec import ParamSpec


def shipped_params_path(node_name: str) -> Path:
    """Return the path of the package's shipped ``config/<node_name>.yaml``."""
    return config_dir() / f'{node_name}.yaml'


def section_matches(key: str, fully_qualified_name: str) -> bool:
    """Whether a parameter file's node key applies to the node ``fully_qualified_name``.

    As rcl reads the file: a key without a leading ``/`` is absolute (``sim_node`` is
    ``/sim_node``), ``/**`` stands for any number of namespace levels, ``/*`` for one name.
    """
    key = key if key.startswith('/') else '/' + key
    pattern = re.escape(key).replace(r'/\*\*', r'(?:/[^/]+)*').replace(r'/\*', r'/[^/]+')
    return re.fullmatch(pattern, fully_qualified_name) is not None


def read_parameter_file(node_name: str, path: str | Path | None = None,
                        namespace: str = '') -> tuple[Path, dict[str, Any]]:
    """Return ``(path, ros__parameters)`` of a node's parameter file (default: shipped).

    The one reader of node parameter files: the ``ros__parameters`` of every section that
    applies to ``<namespace>/<node_name>`` (``section_matches``), merged in file order as
    rcl does. ConfigError naming the file when it is missing, not YAML, or has no such
    section with a ``ros__parameters`` mapping.
    """
    p = Path(path) if path is not None else shipped_params_path(node_name)
    data = load_yaml(p)
    ns = namespace.strip('/')
    fqn = f'/{ns}/{node_name}' if ns else f'/{node_name}'
    sections = [v for k, v in data.items() if isinstance(k, str) and section_matches(k, fqn)]
    if not sections or not all(isinstance(v, Mapping) and isinstance(
            v.get('ros__parameters'), Mapping) for v in sections):
        raise ConfigError(f'{p}: expected a "{node_name}:" (or "/**/{node_name}:") section '
                          f'with a "ros__parameters:" mapping for {fqn}')
    merged: dict[str, Any] = {}
    for v in sections:
        merged.update(flatten_parameters(v['ros__parameters']))
    return p, merged


def flatten_parameters(params: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Return ``ros__parameters`` with nested mappings as dotted names, as rcl reads them.

    ``fault: {encoder_dropout: false}`` is the parameter ``fault.encoder_dropout``.
    """
    out: dict[str, Any] = {}
    for k, v in params.items():
        name = f'{prefix}{k}'
        if isinstance(v, Mapping):
            out.update(flatten_parameters(v, f'{name}.'))
        else:
            out[name] = v
    return out


def load_defaults(node_name: str, specs: Sequence[ParamSpec],
                  path: str | Path | None = None) -> dict[str, Any]:
    """Read the defaults of ``specs`` from a ROS parameter file (``<node>: ros__parameters``).

    Every spec without a ``model_default`` must have a valid value there, and the file may
    hold no other key: otherwise ConfigError naming the problem (the shipped files are
    tested for this).
    """
    p, params = read_parameter_file(node_name, path)
    names = {s.name for s in specs}
    unknown = sorted(set(params) - names)
    if unknown:
        raise ConfigError(f'{p}: unknown parameter(s) {unknown}; known: {sorted(names)}')
    out: dict[str, Any] = {}
    for s in specs:
        if s.model_default:
            if s.name in params:
                raise ConfigError(f'{p}: {s.name!r} takes its default from the motor model '
                                  f'({s.model_default} in the model YAML); not here')
            continue
        if s.name not in params:
            raise ConfigError(f'{p}: parameter {s.name!r} has no default')
        v = params[s.name]
        if s.kind == 'double' and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if s.kind == 'double_array' and isinstance(v, list):
            v = [float(x) if isinstance(x, int) and not isinstance(x, bool) else x for x in v]
        reason = s.check(v)
        if reason:
            raise ConfigError(f'{p}: {reason}')
        out[s.name] = v
    return out
