"""What a live-view client may change, checked as the ROS parameters are; pure.

A :class:`Controls` is a table of named values: each with the :class:`..settings.spec.ParamSpec` a
node declares it with (type, range), a getter and, unless read-only, a setter that applies
it and returns why it refused ('' = taken). :func:`model_controls` is the table of
``ipmc-motor motor --live``: the open-loop drive (amplitude, period, enabled) and the load,
with the model's values read-only beside them. sim_node builds its own over its ROS
parameters (``ros/sim_live.py``).
"""

from __future__ import annotations

import dataclasses
import numbers
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from ..model.drive import MotorDrive
from ..model.errors import excerpt
from ..settings.driver import DriverSettings, amplitude_check
from ..settings.sim import SimSettings, load_torque_check
from ..settings.spec import ParamSpec

#: The drive's amplitude and period and the load, as driver_node and sim_node declare them.
AMPLITUDE = DriverSettings.field_of('amplitude').spec
PERIOD = DriverSettings.field_of('period').spec
LOAD_TORQUE = SimSettings.field_of('load_torque').spec

#: The drive on/off switch: driver_node's ~/enable service (a service, so no settings
#: field), shown as a parameter.
ENABLED = ParamSpec('enabled', 'bool', 'true: drive; false: 0 V (the open-loop phase stops)')


@dataclass(frozen=True)
class Control:
    """One value a client sees: its spec, how to read it, how to set it (None: read-only).

    ``check(value)`` (optional) says why a value the spec takes does not fit the run, or
    ''; ``set`` applies it.
    """

    spec: ParamSpec
    get: Callable[[], Any]
    set: Callable[[Any], str] | None = None
    check: Callable[[Any], str] | None = None


class Controls:
    """A table of controls, by name: read them, set several with every check first.

    A request is all or none: each value is checked (its spec, then its control's
    ``check``) before any is applied. ``batch(values)``, when given, applies the checked
    values instead of each control's ``set`` (sim_node: its ``set_parameters_atomically``)
    and returns the refusals.
    """

    def __init__(self, controls: list[Control],
                 batch: Callable[[dict[str, Any]], list[str]] | None = None):
        self._by_name = {c.spec.name: c for c in controls}
        self._batch = batch

    @property
    def names(self) -> list[str]:
        """Return the names, in table order."""
        return list(self._by_name)

    def spec(self, name: str) -> ParamSpec:
        """Return the spec of ``name`` (KeyError when there is none)."""
        return self._by_name[name].spec

    def values(self, names: list[str] | None = None) -> dict[str, Any]:
        """Return name -> value of ``names`` (all when None or empty; unknown ones left out)."""
        wanted = names or self.names
        return {n: self._by_name[n].get() for n in wanted if n in self._by_name}

    def set(self, name: Any, value: Any) -> str:
        """Set ``name`` to ``value``; return '' when taken, else why it was refused."""
        return '; '.join(self.set_many({name: value}))

    def check(self, values: Mapping[Any, Any]) -> tuple[dict[str, Any], list[str]]:
        """Return ``values`` as they would be applied, and why any of them is refused.

        (A JSON integer is made a double where the spec wants one.)
        """
        checked, refusals = {}, []
        for name, value in values.items():
            c = self._by_name.get(name) if isinstance(name, str) else None
            if c is None:
                refusals.append(f'unknown parameter {excerpt(name)} (this server has: '
                                f'{", ".join(self.names)})')
                continue
            if c.set is None or c.spec.read_only:
                refusals.append(f'{name} is read-only')
                continue
            if (c.spec.kind == 'double' and isinstance(value, int)
                    and not isinstance(value, bool)):
                value = float(value)           # (JSON has one number type)
            checked[name] = value
        for name, value in checked.items():
            c = self._by_name[name]
            why = c.spec.check(value) or (c.check(value) if c.check else '')
            if why:
                refusals.append(why)
        return checked, refusals

    def set_many(self, values: Mapping[Any, Any]) -> list[str]:
        """Set ``values``, all or none; return the refusals' reasons ([] = all taken)."""
        checked, refusals = self.check(values)
        if refusals:
            return refusals
        if self._batch is not None:
            return self._batch(checked)
        return [why for name, value in checked.items()
                if (why := self._by_name[name].set(value))]


def model_constants(config: Any) -> dict[str, Any]:
    """Return the motor config's numbers by their field paths: ``model.<path>`` -> value.

    Every number, flag and tuple of numbers of the (nested, frozen) config, e.g.
    ``model.actuator.constants.electrode_resistance_ohm`` or ``model.stator.tilt_rad``
    (the loaded :class:`.motor_config.MotorConfig`'s fields, in SI: the YAML's ``tilt_deg``
    is ``tilt_rad`` here); texts and unset values are left out.
    """
    out: dict[str, Any] = {}

    def walk(obj: Any, path: str) -> None:
        if dataclasses.is_dataclass(obj):
            for f in dataclasses.fields(obj):
                walk(getattr(obj, f.name), f'{path}.{f.name}')
        elif isinstance(obj, bool):
            out[path] = obj
        elif isinstance(obj, numbers.Integral):
            out[path] = int(obj)
        elif isinstance(obj, numbers.Real):
            out[path] = float(obj)
        elif isinstance(obj, (tuple, list)) and obj and all(
                isinstance(x, numbers.Real) and not isinstance(x, bool) for x in obj):
            out[path] = [float(x) for x in obj]
    walk(config, 'model')
    return out


_KIND_OF = {bool: 'bool', int: 'integer', float: 'double', list: 'double_array'}


def constant_controls(config: Callable[[], Any]) -> list[Control]:
    """Return read-only controls of :func:`model_constants` of ``config()``.

    Read from the current model: a reloaded one shows its own (walked once per model).
    """
    cfg = config()
    seen: list[Any] = [cfg, model_constants(cfg)]      # (the config, its constants)

    def value(name: str) -> Any:
        cfg = config()
        if seen[0] is not cfg:
            seen[:] = [cfg, model_constants(cfg)]
        return seen[1].get(name)
    return [Control(ParamSpec(name, _KIND_OF[type(v)], 'the motor config', read_only=True),
                    lambda n=name: value(n))
            for name, v in seen[1].items()]


def model_controls(sim: Any, drive: MotorDrive, on_change: Callable[[str], None] | None = None
                   ) -> Controls:
    """Return the controls of a model run: ``drive`` (a MotorDrive) on ``sim``.

    ``amplitude``, ``period`` (a new period keeps the waveform point), ``enabled`` and
    ``load_torque`` (at most the motor's blocking torque) are changeable; the model's name,
    actuators, stage angle, voltage limit and time step are read-only, and so is every
    constant of its config (:func:`model_constants`). ``on_change(text)`` hears a warning
    the drive gives about a change it took.
    """
    cfg = sim.config

    def configure(**change: Any) -> str:
        warning = drive.configure(dataclasses.replace(drive.settings, **change))
        if warning and on_change is not None:
            on_change(warning)
        return ''

    def enable(on: bool) -> str:
        if on and not drive.enabled:
            drive.clear_stall()
        drive.enabled = bool(on)
        return ''

    def load(value: float) -> str:
        sim.load_torque_nm = value
        return ''

    def info(name: str, kind: str, text: str, unit: str = '') -> ParamSpec:
        # (what the model is, not a parameter of any node)
        return ParamSpec(name, kind, text, unit, read_only=True)

    def shown(settings: Any, param: str) -> ParamSpec:
        # a node's parameter, shown as the model run has it (not changeable here)
        return dataclasses.replace(settings.field_of(param).spec, read_only=True)

    s = drive.settings
    return Controls([
        Control(AMPLITUDE, lambda: drive.settings.amplitude_v,
                lambda v: configure(amplitude_v=v),
                check=lambda v: amplitude_check(v, drive.settings.max_voltage_v)),
        Control(PERIOD, lambda: drive.settings.period_s, lambda v: configure(period_s=v)),
        Control(ENABLED, lambda: drive.enabled, enable),
        Control(LOAD_TORQUE, lambda: sim.load_torque_nm, load,
                check=lambda v: load_torque_check(v, cfg)),
        Control(shown(DriverSettings, 'model_config'), lambda: cfg.name),
        Control(info('n_actuators', 'integer', 'actuators (strips)'), lambda: sim.n_actuators),
        Control(info('stage_angle', 'double', 'rotor angle of one stage', 'rad'),
                lambda: float(cfg.stage_angle_rad)),
        Control(shown(DriverSettings, 'max_voltage'), lambda: float(s.max_voltage_v)),
        Control(info('load_torque_limit', 'double', 'blocking torque: the largest load',
                     'N m'), lambda: float(sim.load_torque_limit_nm)),
        Control(shown(SimSettings, 'physics_rate'), lambda: 1.0 / cfg.time_step_s),
    ] + constant_controls(lambda: cfg))


__all__ = ['Control', 'Controls', 'ENABLED', 'constant_controls', 'model_constants',
           'model_controls']
