"""Parameter declaration for the nodes: ranges in code, defaults from the shipped YAML.

Where the values come from, in order of precedence:

1. ``--ros-args -p name:=value`` and ``--ros-args --params-file FILE`` (rclpy overrides);
2. the default, from one of two places, never both:

   * a parameter that describes the motor (``ParamSpec.model_default``, e.g. the drive's
     amplitude or the voltage limit) takes its default from the motor model the node
     loads (``model_config``), so the motor YAML is the one source of the motor's values;
   * every other parameter from the package's shipped ``config/<node>.yaml``
     (``<node>: ros__parameters:``): the node reads it at start and declares each
     parameter with the value it finds there. A parameter missing from the shipped file,
     or one there that the model supplies, is a packaging error (ConfigError at start,
     and a unit test checks the files).

What the code holds is what YAML cannot say: the type, the allowed range
(``FloatingPointRange``/``IntegerRange`` in the ``ParameterDescriptor``, enforced by
rclpy), the allowed choices of string parameters, whether the parameter is read-only,
and a description. An override that fails these checks is refused at start with a log
line naming the problem and the shipped default is used instead (the node keeps running);
at run time ``ros2 param set`` gets the refusal and its reason back.

No rclpy import at module level beyond the message types, so ``--help`` stays fast.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ..bag.errors import BagError
from ..model.config import config_dir, load_yaml
from ..model.errors import ConfigError, excerpt
from ..spec import ParamSpec

# A check of a whole value set: returns (reason, names of the parameters involved), or
# ('', ()) when the combination is allowed.
CrossCheck = Callable[[dict[str, Any]], tuple[str, tuple[str, ...]]]


class StartupError(ConfigError):
    """A node cannot start on what it was given: a parameter, a params file, its model."""


#: Parameters rclpy declares or reads on every node: overrides of these are not unknown.
RCLPY_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})


@dataclass
class Declared:
    """What :func:`declare_all` declared: the values in force and the model it loaded."""

    values: dict[str, Any] = field(default_factory=dict)
    model: Any = None
    specs: list[ParamSpec] = field(default_factory=list)    # every one declared


def model_defaults(specs: Sequence[ParamSpec], config: Any) -> dict[str, Any]:
    """Return the defaults the motor model ``config`` gives (specs with ``model_default``)."""
    out: dict[str, Any] = {}
    for s in specs:
        if not s.model_default:
            continue
        v: Any = config
        for part in s.model_default.split('.'):
            v = getattr(v, part)
        out[s.name] = [float(x) for x in v] if s.kind == 'double_array' else (
            float(v) if s.kind == 'double' else v)
    return out


def default_text(spec: ParamSpec, defaults: Mapping[str, Any]) -> str:
    """Return how ``--help`` shows a default: the value, or where the model keeps it."""
    if spec.model_default:
        return f"model_config's {spec.model_default}"
    return repr(defaults.get(spec.name, '?'))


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


# A check of a value set against the loaded model: returns a reason, or '' when it fits.
ModelCheck = Callable[[dict[str, Any], Any], str]
# Specs that depend on the declared values and the model, with their defaults.
MoreSpecs = Callable[[dict[str, Any], Any], tuple[Sequence['ParamSpec'], Mapping[str, Any]]]


def declare_all(node: Any, specs: Sequence[ParamSpec], defaults: Mapping[str, Any],
                cross_check: CrossCheck | None = None,
                load_model: Callable[[str], Any] | None = None,
                model_check: ModelCheck | None = None,
                more_specs: MoreSpecs | None = None, more_prefix: str = '') -> Declared:
    """Declare every spec on ``node`` with its default and descriptor; refuse a bad start.

    As an rcl node refuses a bad argument, the node does not start on a bad one:
    StartupError naming the problem for a user override (``-p`` or ``--params-file``)
    that breaks a spec, a combination ``cross_check`` refuses (it returns a reason or ''),
    a ``model_config`` that does not load, or values the loaded model refuses
    (``model_check(values, config)``). An override no spec declares is logged as a warning
    naming it (rclpy would ignore it silently).

    ``load_model(name)`` returns ``(model, MotorConfig)`` or the reason it cannot load
    ``name``. Given it, ``model_config`` is declared first and loaded, and the specs with a
    ``model_default`` take their defaults from the loaded model.

    ``more_specs(values, model)`` returns specs that depend on the others (sim_node's
    per-actuator faults, named by ``actuator_names``) and their defaults; they are
    declared last, checked by ``cross_check`` and ``model_check`` with the rest, and
    their names all start with ``more_prefix`` (an unknown override under it is warned
    about once they are known).
    """
    overrides = getattr(node, '_parameter_overrides', {})
    warn_unknown_overrides(node, specs, skip_prefix=more_prefix)
    result = Declared()
    defaults = dict(defaults)
    rest = list(specs)
    config = None
    if load_model is not None:
        first = [s for s in specs if s.name == 'model_config']
        rest = [s for s in specs if s.name != 'model_config']
        _declare(node, first, defaults, overrides, result)
        loaded = load_model(result.values['model_config'])
        if isinstance(loaded, str):
            raise StartupError(loaded)
        result.model, config = loaded
        defaults.update(model_defaults(specs, config))
    _declare(node, rest, defaults, overrides, result)
    result.specs = list(specs)
    if more_specs is not None:
        extra, extra_defaults = more_specs(result.values, result.model)
        _declare(node, extra, extra_defaults, overrides, result)
        result.specs += list(extra)
        if more_prefix:
            warn_unknown_overrides(node, result.specs, only_prefix=more_prefix)
    if cross_check is not None:
        reason, _ = cross_check(result.values)
        if reason:
            raise StartupError(f'parameters refused: {reason}')
    if model_check is not None and config is not None:
        reason = model_check(result.values, config)
        if reason:
            raise StartupError(f'parameters refused: {reason}')
    return result


def _declare(node: Any, specs: Sequence[ParamSpec], defaults: Mapping[str, Any],
             overrides: Mapping[str, Any], result: Declared) -> None:
    log = node.get_logger()
    declared_with = node.__dict__.setdefault('_declared_defaults', {})
    for s in specs:
        default = defaults[s.name]
        if node.has_parameter(s.name):     # a managed node configured again: its value now
            value = _plain(node.get_parameter(s.name).value)
            if (not s.read_only and s.name in declared_with
                    and value == declared_with[s.name] and value != default):
                # still at the default it was declared with, which changed (another
                # model_config set while unconfigured): it follows the new default
                from rclpy.parameter import Parameter
                node.set_parameters([Parameter(s.name, value=default)])
                value = default
                log.info(f'{s.name}: {default!r}, the default of the model now configured')
            declared_with[s.name] = default
            result.values[s.name] = value
            continue
        if s.name in overrides:
            reason = s.check(_plain(overrides[s.name].value))
            if reason:
                raise StartupError(f'parameter override refused: {reason}')
        try:
            p = node.declare_parameter(s.name, default, s.descriptor())
        except Exception as exc:  # rclpy's own checks (type, range) as a last line
            raise StartupError(f'parameter override refused: {s.name}: '
                               f'{excerpt(str(exc), 200)}') from None
        declared_with[s.name] = default
        result.values[s.name] = _plain(p.value)


def check_changes(specs: Mapping[str, ParamSpec], current: Mapping[str, Any],
                  changes: Sequence[Any],
                  cross_check: CrossCheck | None = None) -> tuple[dict[str, Any], str]:
    """Validate run-time parameter changes (rclpy ``Parameter`` objects).

    Returns the merged value set and '' when every change is allowed, else the reason.
    rclpy has already applied the descriptor (type, range, read-only) before this.
    """
    merged = dict(current)
    for p in changes:
        spec = specs.get(p.name)
        if spec is None:
            continue
        v = _plain(p.value)
        reason = spec.check(v)
        if reason:
            return merged, reason
        merged[p.name] = v
    if cross_check is not None:
        reason, _ = cross_check(merged)
        if reason:
            return merged, reason
    return merged, ''


def _plain(v: Any) -> Any:
    """Turn rclpy's array values (array.array, tuple) into plain lists."""
    if isinstance(v, (str, bytes, bool, int, float)) or v is None:
        return v
    try:
        return list(v)
    except TypeError:
        return v


def params_help(node_name: str, specs: Sequence[ParamSpec],
                defaults: Mapping[str, Any] | None = None) -> str:
    """Return the parameter list of a ``--help``: name, type, unit, default, range, text."""
    if defaults is None:
        try:
            defaults = load_defaults(node_name, specs)
        except ConfigError:                      # still list the parameters
            defaults = {}
    lines = [f'Parameters (defaults from {_shipped_name(node_name)}):']
    for s in specs:
        rng = ''
        if s.low is not None or s.high is not None:
            rng = f' range [{s.low}, {s.high}]'
        if s.choices:
            rng = f' one of {list(s.choices)}'
        ro = ' (read-only)' if s.read_only else ''
        unit = f' {s.unit}' if s.unit else ''
        lines.append(f'  {s.name} ({s.kind}{unit}) = {default_text(s, defaults)}{rng}{ro}')
        lines.append(f'      {s.description}')
    return '\n'.join(lines)


def usage_text(prog: str, summary: str, specs: Sequence[ParamSpec], defaults: Mapping[str, Any],
               topics: Sequence[tuple[str, str, str]],
               services: Sequence[tuple[str, str, str]]) -> str:
    """Return the ``--help`` text: synopsis, parameters with defaults/ranges, topics."""
    lines = [f'usage: {prog} [--help] [--ros-args [-p NAME:=VALUE] [--params-file FILE] '
             '[-r FROM:=TO] ...]', '', summary, '', params_help(prog, specs, defaults)]
    lines += ['', 'Topics:']
    lines += [f'  {d:4} {n} [{t}]' for d, n, t in topics]
    lines += ['', 'Services:']
    lines += [f'  {n} [{t}] {d}' for n, t, d in services]
    return '\n'.join(lines) + '\n'


def _shipped_name(prog: str) -> str:
    try:
        return str(shipped_params_path(prog))
    except ConfigError:
        return f'config/{prog}.yaml'


class RefusalCounting:
    """Node mixin: every refused parameter change is logged (throttled) and counted.

    rclpy refuses an out-of-range, read-only or wrongly typed value from the descriptor
    before any on-set callback runs, so a node's own callback never sees those refusals.
    This mixin looks at the results of both public entry points instead (the parameter
    services call ``set_parameters_atomically``, in-process code ``set_parameters``) and
    hands every refusal, whoever made it, to the node's ``_on_parameter_refused(reason)``.
    Put it before ``Node`` in the bases.
    """

    def _on_parameter_refused(self, reason: str) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def _note_refusal(self, result: Any) -> None:
        if not result.successful:
            self._on_parameter_refused(result.reason or 'refused')

    def set_parameters(self, parameter_list: list[Any]) -> list[Any]:
        """Set parameters one by one (rclpy semantics); count and log each refusal."""
        from rclpy.exceptions import ParameterException
        try:
            results = super().set_parameters(parameter_list)  # type: ignore[misc]
        except ParameterException as exc:
            self._on_parameter_refused(str(exc))
            raise
        for result in results:
            self._note_refusal(result)
        return results

    def set_parameters_atomically(self, parameter_list: list[Any]) -> Any:
        """Set parameters all or none (rclpy semantics); count and log a refusal."""
        from rclpy.exceptions import ParameterException
        try:
            result = super().set_parameters_atomically(parameter_list)  # type: ignore[misc]
        except ParameterException as exc:
            self._on_parameter_refused(str(exc))
            raise
        self._note_refusal(result)
        return result


# --------------------------------------------------------------------------- read-only
# (the recorder and replay declare read-only parameters with their shipped defaults)


def warn_unknown_overrides(node: Any, specs: Sequence[ParamSpec], skip_prefix: str = '',
                           only_prefix: str = '') -> list[str]:
    """Log a warning naming the overrides no spec declares (rclpy ignores them); return them.

    Names under ``skip_prefix`` are left to the caller (declared later); with
    ``only_prefix``, only the names under it are judged (those declared later).
    """
    names = {s.name for s in specs}
    unknown = sorted(k for k in getattr(node, '_parameter_overrides', {})
                     if k not in names and k not in RCLPY_PARAMETERS
                     and not k.startswith('qos_overrides.')
                     and not (skip_prefix and k.startswith(skip_prefix))
                     and k.startswith(only_prefix))
    if unknown:
        node.get_logger().warn(f'unknown parameter override(s) {unknown}: '
                               f'{node.get_name()} has no such parameter; ignored '
                               '(--help lists them)')
    return unknown


def declare_read_only_specs(node: Any, node_name: str,
                            specs: Sequence[ParamSpec]) -> dict[str, Any]:
    """Declare every spec read-only with its shipped default; return the values.

    For the tools that exit on a bad parameter (recorder, replay): an unknown override is
    a warning naming it (as in ``declare_all``), an override rclpy refuses (type, range)
    raises its ParameterException, one that breaks a spec's own check (choices, entries)
    raises BagError naming it; an unusable shipped file too.
    """
    try:
        defaults = load_defaults(node_name, specs)
    except ConfigError as exc:
        raise BagError(f'shipped parameter file is unusable: {exc}') from None
    warn_unknown_overrides(node, specs)
    values: dict[str, Any] = {}
    for s in specs:
        desc = s.descriptor()
        desc.read_only = True
        v = _plain(node.declare_parameter(s.name, defaults[s.name], desc).value)
        reason = s.check(v)
        if reason:
            raise BagError(f'parameter {reason}')
        values[s.name] = v
    return values
