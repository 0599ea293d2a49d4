"""The settings schema: frozen dataclasses whose fields say their parameter; ROS-free.

A settings class is a frozen dataclass of :class:`Settings` whose fields are made with
:func:`setting`: the Python name carries the SI unit (``max_voltage_v``), the metadata the
ROS parameter it is (``max_voltage``), its range (from ``model/limits.py``), read-only
flag, one-line doc and where its default comes from: the motor model (``model=``, the
dotted :class:`.model.motor_config.MotorConfig` attribute, mostly the motor YAML's own
key, e.g. ``drive.max_voltage_v``) or the node's shipped ``config/<node>.yaml``. The
parameter kind follows from the field's type (float: double, int: integer, bool, str,
tuple[float, ...]: double array, tuple[str, ...]: string array).

An instance is valid or it does not exist: construction checks every field against its
spec and then the class's :meth:`Settings.cross_check` (a combination of fields), raising
:class:`SettingsError` with the reason, in the words a ROS user gets back from
``ros2 param set`` (the parameter's own name). From the same fields come the ROS
parameters (:meth:`Settings.specs` -> descriptors in ``ros/params.py``), the CLI flags
(``cli/common.setting_flags``) and the live view's controls (``live/controls.py``).

Why dataclasses and not pydantic: the checks are the ones rcl's descriptors make (ranges
inclusive, a double written without a dot refused, exact array lengths), and their
messages are the ones a ROS user sees; pydantic would validate a second time with its own
coercions (``1`` into ``1.0``, ``'1'`` into ``1``) and messages, and add a dependency the
nodes load at start. What the schema needs of a library, the standard ``dataclasses``
metadata holds.
"""

from __future__ import annotations

import dataclasses
import operator
import typing
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping, Sequence, TypeVar

from ..model.errors import ConfigError
from .spec import ParamSpec

S = TypeVar('S', bound='Settings')


class SettingsError(ConfigError):
    """A settings value or combination is refused; the message names the parameter."""


@dataclass(frozen=True)
class Meta:
    """What a settings field is as a parameter (see :func:`setting`)."""

    param: str
    doc: str
    unit: str = ''
    low: float | None = None
    high: float | None = None
    step: int = 0
    choices: tuple[str, ...] = ()
    read_only: bool = False
    length: int = 0
    elem_low: float | None = None
    elem_high: float | None = None
    blank_entries: bool = False
    model: str = ''               # dotted MotorConfig attribute giving the default


def setting(param: str, doc: str, unit: str = '', low: float | None = None,
            high: float | None = None, *, step: int = 0, choices: Sequence[str] = (),
            read_only: bool = False, length: int = 0, elem_low: float | None = None,
            elem_high: float | None = None, blank_entries: bool = False,
            model: str = '') -> Any:
    """Return a dataclass field that is the parameter ``param`` (no Python default).

    ``low``/``high``: the inclusive range of a number; ``choices``: the allowed strings;
    ``elem_low``/``elem_high``/``length``: of an array; ``model``: the default comes from
    the motor model at that path, else from the node's shipped YAML.
    """
    meta = Meta(param, doc, unit, low, high, step, tuple(choices), read_only, length,
                elem_low, elem_high, blank_entries, model)
    return dataclasses.field(metadata={'setting': meta})


_KINDS: dict[Any, str] = {float: 'double', int: 'integer', bool: 'bool', str: 'string',
                          tuple[float, ...]: 'double_array', tuple[str, ...]: 'string_array'}


@dataclass(frozen=True)
class Field:
    """One settings field: its Python name, its kind and what it is as a parameter."""

    name: str
    kind: str
    meta: Meta
    spec: ParamSpec                # (made once from kind and meta: _spec_of)


def _spec_of(kind: str, m: Meta) -> ParamSpec:
    return ParamSpec(m.param, kind, m.doc, m.unit, m.low, m.high, m.step, m.choices,
                     m.read_only, m.length, m.elem_low, m.elem_high, m.model, m.blank_entries)


@dataclass(frozen=True)
class Settings:
    """Base of the settings classes: checked at construction, made from parameters."""

    #: The node whose shipped ``config/<NODE>.yaml`` gives the defaults not from the model.
    NODE: ClassVar[str] = ''

    def __post_init__(self) -> None:
        for f in self.fields():
            value = getattr(self, f.name)
            if f.kind.endswith('_array') and isinstance(value, list):
                object.__setattr__(self, f.name, tuple(value))     # (frozen: hashable)
                value = tuple(value)
            reason = f.spec.check(value)
            if reason:
                raise SettingsError(reason)
        reason, _ = self.cross_check()
        if reason:
            raise SettingsError(reason)

    def cross_check(self) -> tuple[str, tuple[str, ...]]:
        """Return why this combination is refused and the parameters involved, or ''."""
        return '', ()

    # ------------------------------------------------------------------ the schema
    @classmethod
    def fields(cls) -> tuple[Field, ...]:
        """Return the settings fields, in declaration order."""
        return _fields(cls)

    @classmethod
    def specs(cls) -> tuple[ParamSpec, ...]:
        """Return the parameter specs of the fields (what the node declares)."""
        return tuple(f.spec for f in cls.fields())

    @classmethod
    def field_of(cls, param: str) -> Field:
        """Return the field of parameter ``param`` (KeyError if none)."""
        return _by_param(cls)[param]

    # ------------------------------------------------------------------ values
    @classmethod
    def from_params(cls: type[S], values: Mapping[str, Any]) -> S:
        """Return the settings of a parameter set (by parameter name); SettingsError if refused.

        Every field's parameter must be in ``values``; other names are ignored (those of
        another schema, as sim_node's per-actuator faults).
        """
        missing = [f.meta.param for f in cls.fields() if f.meta.param not in values]
        if missing:
            raise SettingsError(f'no value for {missing}')
        return cls(**{f.name: plain_value(values[f.meta.param]) for f in cls.fields()})

    def params(self) -> dict[str, Any]:
        """Return the parameter values (by parameter name; arrays as lists)."""
        return {f.meta.param: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in self.fields()}

    def replace(self: S, **fields: Any) -> S:
        """Return these settings with Python-named ``fields`` changed; SettingsError if refused."""
        return dataclasses.replace(self, **fields)

    def with_params(self: S, changes: Mapping[str, Any]) -> S:
        """Return these settings with parameter ``changes``; SettingsError if refused."""
        by = _by_param(type(self))
        kw = {by[k].name: plain_value(v) for k, v in changes.items() if k in by}
        return self.replace(**kw)

    @classmethod
    def model_defaults(cls, config: Any) -> dict[str, Any]:
        """Return the defaults motor ``config`` gives (the fields with ``model=``)."""
        return model_defaults(cls.specs(), config)

    @classmethod
    def for_model(cls: type[S], config: Any, **fields: Any) -> S:
        """Return the node's settings for motor ``config`` as it starts with no overrides.

        The shipped defaults, those of ``config`` (``model=`` fields) and ``model_config``
        named after it, with ``fields`` (Python names, e.g. ``amplitude_v=1.5``) changed.
        """
        values = {**cls.shipped_defaults(), **cls.model_defaults(config)}
        if 'model_config' in _by_param(cls):
            values['model_config'] = config.name
        return cls.from_params(values).replace(**fields)

    @classmethod
    def shipped_defaults(cls, path: Any = None) -> dict[str, Any]:
        """Return the defaults of the node's shipped YAML (or ``path``): the other fields."""
        from .files import load_defaults
        return load_defaults(cls.NODE, cls.specs(), path)


def model_defaults(specs: Sequence[ParamSpec], config: Any) -> dict[str, Any]:
    """Return the defaults the motor ``config`` gives the specs with a ``model_default``.

    The one reader of those paths (:class:`.model.motor_config.MotorConfig` attributes:
    ``drive.max_voltage_v`` is the motor YAML's key too).
    """
    out: dict[str, Any] = {}
    for s in specs:
        if s.model_default:
            v = operator.attrgetter(s.model_default)(config)
            out[s.name] = ([float(x) for x in v] if s.kind == 'double_array'
                           else float(v) if s.kind == 'double' else v)
    return out


def plain_value(v: Any) -> Any:
    """Return rclpy's array values (array.array, tuple) as lists, the rest as they are.

    (A settings instance holds its arrays as tuples: ``Settings.__post_init__``.)
    """
    if isinstance(v, (str, bytes, bool, int, float)) or v is None:
        return v
    try:
        return list(v)
    except TypeError:
        return v


_FIELDS: dict[type, tuple[Field, ...]] = {}
_BY_PARAM: dict[type, dict[str, Field]] = {}


def _fields(cls: type) -> tuple[Field, ...]:
    if cls in _FIELDS:
        return _FIELDS[cls]
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        meta = f.metadata.get('setting')
        if meta is None:
            continue
        kind = _KINDS.get(hints[f.name])
        if kind is None:
            raise TypeError(f'{cls.__name__}.{f.name}: no parameter kind for {hints[f.name]}')
        out.append(Field(f.name, kind, meta, _spec_of(kind, meta)))
    _FIELDS[cls] = tuple(out)
    return _FIELDS[cls]


def _by_param(cls: type) -> dict[str, Field]:
    if cls not in _BY_PARAM:
        _BY_PARAM[cls] = {f.meta.param: f for f in _fields(cls)}
    return _BY_PARAM[cls]
