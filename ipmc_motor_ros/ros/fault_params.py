"""sim_node's ``fault.*`` parameters and the :class:`.model.faults.Faults` they make.

Per actuator, named by ``actuator_names`` (``fault.ipmc_2.open_circuit``, ...; defaults:
a healthy strip, from :data:`.model.faults.HEALTHY`); those of the encoder and the
command path (``fault.encoder_dropout``, ...) are fields of
:class:`..settings.sim.SimSettings`. Every one changes at run time (``ros2 param set``), so a
change is on ``/parameter_events`` and in a bag that records it.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ..model import limits as lim
from ..model.faults import HEALTHY, ActuatorFault
from ..settings.spec import ParamSpec

PREFIX = 'fault.'

#: (parameter leaf, ActuatorFault field, ParamSpec keywords) of each actuator's faults.
ACTUATOR_FAULTS = (
    ('resistance_factor', 'resistance_factor', dict(
        kind='double', unit='', low=lim.RESISTANCE_FACTOR_RANGE[0],
        high=lim.RESISTANCE_FACTOR_RANGE[1],
        description='factor on the strip\'s electrode resistance Ra (cracked electrodes); '
                    '1 = as identified')),
    ('open_circuit', 'open_circuit', dict(
        kind='bool', description='no current reaches the strip (a broken lead); it keeps '
                                 'its charge but for the leakage')),
    ('short_circuit', 'short_circuit', dict(
        kind='bool', description='the strip\'s electrodes bridged: it draws U / (factor Ra), '
                                 'the polymer discharges through Rc, it bends nothing')),
    ('dehydration_rate', 'dehydration_rate_per_s', dict(
        kind='double', unit='1/s', low=lim.DEHYDRATION_RATE_RANGE_PER_S[0],
        high=lim.DEHYDRATION_RATE_RANGE_PER_S[1],
        description='the strip dries: its bending fades as exp(-rate t) (less water '
                    'carried by the cations); 0 = stops drying (a reset wets it again)')),
    ('stuck', 'stuck', dict(
        kind='bool', description='the strip does not move: rigid where it is (caught '
                                 'against a tooth)')),
)

def actuator_param(name: str, leaf: str) -> str:
    """Return the parameter name of actuator ``name``'s fault ``leaf``."""
    return f'{PREFIX}{name}.{leaf}'


def actuator_fault_specs(names: Sequence[str]) -> list[ParamSpec]:
    """Return the fault parameters of the actuators ``names``."""
    out = []
    for name in names:
        for leaf, _, kw in ACTUATOR_FAULTS:
            kw = dict(kw)
            kw['description'] = f'fault of {name}: ' + kw['description']
            out.append(ParamSpec(actuator_param(name, leaf), **kw))
    return out


def actuator_fault_defaults(names: Sequence[str]) -> dict[str, Any]:
    """Return the defaults of :func:`actuator_fault_specs`: every strip healthy."""
    return {actuator_param(name, leaf): getattr(HEALTHY, attr)
            for name in names for leaf, attr, _ in ACTUATOR_FAULTS}


def actuator_faults(values: Mapping[str, Any], names: Sequence[str]) -> tuple[ActuatorFault, ...]:
    """Return the actuators' faults the parameter ``values`` set (ConfigError if refused)."""
    return tuple(ActuatorFault(**{attr: values[actuator_param(name, leaf)]
                                  for leaf, attr, _ in ACTUATOR_FAULTS}) for name in names)


def named_actuators(values: Mapping[str, Any]) -> list[str]:
    """Return the actuator names that have fault parameters in ``values``."""
    leaf = ACTUATOR_FAULTS[0][0]
    return [k[len(PREFIX):-len(leaf) - 1] for k in values
            if k.startswith(PREFIX) and k.endswith('.' + leaf)]


def fault_check(values: Mapping[str, Any]) -> tuple[str, tuple[str, ...]]:
    """Return why the per-actuator fault parameters in ``values`` cannot hold, and which."""
    from ..model.errors import ConfigError
    names = named_actuators(values)
    for name in names:
        pair = (actuator_param(name, 'open_circuit'), actuator_param(name, 'short_circuit'))
        if values.get(pair[0]) and values.get(pair[1]):
            return (f'{pair[0]} and {pair[1]} both true: a strip is open or shorted, not '
                    'both'), pair
    try:
        actuator_faults(values, names)
    except (ConfigError, KeyError) as exc:
        return str(exc), ()
    return '', ()


def actuator_fault_table(names: Sequence[str]) -> tuple[list[ParamSpec], dict[str, Any]]:
    """Return the fault parameters of the actuators ``names`` and their defaults."""
    return actuator_fault_specs(names), actuator_fault_defaults(names)


def fault_help() -> str:
    """Return the per-actuator fault parameters' part of sim_node's ``--help``."""
    per_actuator = '\n'.join(
        f'  fault.<actuator>.{leaf} ({kw["kind"]}, default {getattr(HEALTHY, attr)!r}): '
        f'{kw["description"]}' for leaf, attr, kw in ACTUATOR_FAULTS)
    return ('\nPer-actuator faults (<actuator>: an actuator_names entry, e.g. '
            'fault.ipmc_2.open_circuit; changeable at run time; docs/faults.md):\n'
            + per_actuator + '\n')
