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
and a description. An override that fails these checks is refused at start: one line
naming the problem and exit status 2 (:class:`StartupError`, as rcl nodes do); at run
time ``ros2 param set`` gets the refusal and its reason back and the node keeps running.

No rclpy import at module level beyond the message types, so ``--help`` stays fast.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence, TypeVar

from ..model.errors import ConfigError, ModelError, excerpt
from ..settings.files import load_defaults, shipped_params_path
from ..settings.schema import Settings, SettingsError, model_defaults, plain_value
from ..settings.spec import ParamSpec

S = TypeVar('S', bound=Settings)

# A check of a whole value set: returns (reason, names of the parameters involved), or
# ('', ()) when the combination is allowed.
CrossCheck = Callable[[dict[str, Any]], tuple[str, tuple[str, ...]]]


class StartupError(ConfigError):
    """A node cannot start on what it was given: a parameter, a params file, its model."""


#: Parameters rclpy declares or reads on every node: overrides of these are not unknown.
RCLPY_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})


@dataclass
class Declared:
    """What :func:`declare_all` declared: the settings, the values, the model config."""

    values: dict[str, Any] = field(default_factory=dict)    # every one, by parameter name
    config: Any = None                                      # the MotorConfig loaded
    specs: list[ParamSpec] = field(default_factory=list)    # every one declared
    settings: Any = None                                    # the settings class's instance


def default_text(spec: ParamSpec, defaults: Mapping[str, Any]) -> str:
    """Return how ``--help`` shows a default: the value, or the motor YAML key it is read from."""
    if spec.model_default:
        from ..model.motor_config import yaml_key
        return f"model_config's {yaml_key(spec.model_default)}"
    return repr(defaults.get(spec.name, '?'))


# A check of the settings against the loaded model: returns a reason, or '' when it fits.
ModelCheck = Callable[[Any, Any], str]
# Specs that depend on the declared values and the model, with their defaults.
MoreSpecs = Callable[[dict[str, Any], Any], tuple[Sequence['ParamSpec'], Mapping[str, Any]]]


def declare_all(node: Any, settings: type[Settings], defaults: Mapping[str, Any],
                cross_check: CrossCheck | None = None,
                load_config: Callable[[str], Any] | None = None,
                model_check: ModelCheck | None = None,
                more_specs: MoreSpecs | None = None, more_prefix: str = '') -> Declared:
    """Declare every field of ``settings`` on ``node`` with its default and descriptor.

    Returns them as an instance of ``settings`` (``Declared.settings``). As an rcl node
    refuses a bad argument, the node does not start on a bad one: StartupError naming the
    problem for a user override (``-p`` or ``--params-file``) that breaks a spec, a
    combination the settings class refuses, a combination of the other parameters
    ``cross_check`` refuses (it returns a reason or ''), a ``model_config`` that does not
    load, or settings the loaded model refuses (``model_check(settings, config)``). An
    override no spec declares is logged as a warning naming it (rclpy would ignore it
    silently).

    ``load_config(name)`` returns the MotorConfig of ``name`` or the reason it cannot load
    (:func:`try_config`). Given it, ``model_config`` is declared first and loaded, and the
    specs with a ``model_default`` take their defaults from the loaded config. Nothing is
    built from it here: a node builds its model once every check has passed.

    ``more_specs(values, config)`` returns specs that depend on the others (sim_node's
    per-actuator faults, named by ``actuator_names``) and their defaults; they are
    declared last, checked by ``cross_check`` and ``model_check`` with the rest, and
    their names all start with ``more_prefix`` (an unknown override under it is warned
    about once they are known).
    """
    specs = settings.specs()
    overrides = getattr(node, '_parameter_overrides', {})
    warn_unknown_overrides(node, specs, skip_prefix=more_prefix)
    result = Declared()
    defaults = dict(defaults)
    rest = list(specs)
    config = None
    if load_config is not None:
        first = [s for s in specs if s.name == 'model_config']
        rest = [s for s in specs if s.name != 'model_config']
        _declare(node, first, defaults, overrides, result)
        config = load_config(result.values['model_config'])
        if isinstance(config, str):
            raise StartupError(config)
        result.config = config
        defaults.update(model_defaults(specs, config))
    _declare(node, rest, defaults, overrides, result)
    result.specs = list(specs)
    if more_specs is not None:
        extra, extra_defaults = more_specs(result.values, result.config)
        _declare(node, extra, extra_defaults, overrides, result)
        result.specs += list(extra)
        if more_prefix:
            warn_unknown_overrides(node, result.specs, only_prefix=more_prefix)
    try:
        result.settings = settings.from_params(result.values)
    except SettingsError as exc:
        raise StartupError(f'parameters refused: {exc}') from None
    if cross_check is not None:
        reason, _ = cross_check(result.values)
        if reason:
            raise StartupError(f'parameters refused: {reason}')
    if model_check is not None and config is not None:
        reason = model_check(result.settings, config)
        if reason:
            raise StartupError(f'parameters refused: {reason}')
    return result


def model_refusal(name: str, exc: BaseException) -> str:
    """Return the one line that says why model_config ``name`` is refused (``exc``)."""
    return f'model_config {name!r}: {exc}'


def try_config(name: str) -> Any:
    """Return the MotorConfig of model ``name``, or why it cannot be loaded (one line)."""
    from ..model.motor_config import load_motor_config
    try:
        return load_motor_config(name)
    except (ModelError, OSError, ValueError) as exc:
        return model_refusal(name, exc)


def _declare(node: Any, specs: Sequence[ParamSpec], defaults: Mapping[str, Any],
             overrides: Mapping[str, Any], result: Declared) -> None:
    log = node.get_logger()
    declared_with = node.__dict__.setdefault('_declared_defaults', {})
    for s in specs:
        default = defaults[s.name]
        if node.has_parameter(s.name):     # a managed node configured again: its value now
            value = plain_value(node.get_parameter(s.name).value)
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
            reason = s.check(plain_value(overrides[s.name].value))
            if reason:
                raise StartupError(f'parameter override refused: {reason}')
        try:
            p = node.declare_parameter(s.name, default, s.descriptor())
        except Exception as exc:  # rclpy's own checks (type, range) as a last line
            raise StartupError(f'parameter override refused: {s.name}: '
                               f'{excerpt(str(exc), 200)}') from None
        declared_with[s.name] = default
        result.values[s.name] = plain_value(p.value)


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
        v = plain_value(p.value)
        reason = spec.check(v)
        if reason:
            return merged, reason
        merged[p.name] = v
    if cross_check is not None:
        reason, _ = cross_check(merged)
        if reason:
            return merged, reason
    return merged, ''


def settings_change(settings: Settings, changes: Sequence[Any]) -> tuple[Any, str]:
    """Return ``(new settings, '')`` of run-time changes (rclpy ``Parameter`` objects).

    Or ``(None, reason)`` when the settings refuse them. Parameters that are not fields of
    ``settings`` (sim_node's per-actuator faults) are left to the caller.
    """
    try:
        return settings.with_params({p.name: plain_value(p.value) for p in changes}), ''
    except SettingsError as exc:
        return None, str(exc)


def narrow_range(node: Any, spec: ParamSpec, low: float, high: float, words: str) -> None:
    """Give the double parameter of ``spec`` the range [low, high], ``words`` on its text."""
    from rcl_interfaces.msg import FloatingPointRange
    d = spec.descriptor()
    d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
    d.description += words
    node.set_descriptor(spec.name, d)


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
    hands every refusal, whoever made it, to ``_on_parameter_refused(reason)``: a warning
    (throttled) and ``refusals.refused(reason)``, the node's counters once it has them
    (the refusals while it declares its parameters are counted in ``refused_early``).
    Put it before ``Node`` in the bases.
    """

    refusals: Any = None
    refused_early = 0

    def _on_parameter_refused(self, reason: str) -> None:
        if self.refusals is not None:
            self.refusals.refused(reason)
        else:                           # (inside declare_all, before the counters exist)
            self.refused_early += 1
        self.get_logger().warn(f'parameter change refused: {reason}',  # type: ignore[attr-defined]
                               throttle_duration_sec=1.0)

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


def declare_read_only(node: Any, settings: type[S]) -> S:
    """Declare every field of ``settings`` read-only with its shipped default; return them.

    For the tools that exit on a bad parameter (recorder, replay): an unknown override is
    a warning naming it (as in ``declare_all``), an override rclpy refuses (type, range)
    raises its ParameterException, one the settings refuse (choices, entries) raises
    StartupError naming it; an unusable shipped file too.
    """
    specs = settings.specs()
    try:
        defaults = settings.shipped_defaults()
    except ConfigError as exc:
        raise StartupError(f'shipped parameter file is unusable: {exc}') from None
    warn_unknown_overrides(node, specs)
    values: dict[str, Any] = {}
    for s in specs:
        desc = s.descriptor()
        desc.read_only = True
        values[s.name] = plain_value(node.declare_parameter(s.name, defaults[s.name], desc).value)
    try:
        return settings.from_params(values)
    except SettingsError as exc:
        raise StartupError(f'parameter {exc}') from None
