"""sim_node's ``fault.*`` parameters and the :class:`.model.faults.Faults` they make.

Per actuator, named by ``actuator_names`` (``fault.ipmc_2.open_circuit``, ...; defaults:
a healthy strip, from :data:`.model.faults.HEALTHY`); those of the encoder and the
command path (``fault.encoder_dropout``, ...) are fields of
:class:`..settings.sim.SimSettings`. Every one changes at run time (``ros2 param set``), so a
change is on ``/parameter_events`` and in a bag that records it.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, Sequence

from ..model.faults import HEALTHY, ActuatorFault
from ..settings.sim import ActuatorFaultSettings
from ..settings.spec import ParamSpec

PREFIX = 'fault.'

#: (parameter leaf, ActuatorFault field, ParamSpec) of each actuator's faults: the fields
#: of ActuatorFaultSettings.
ACTUATOR_FAULTS = tuple((f.meta.param, f.name, f.spec) for f in ActuatorFaultSettings.fields())


def actuator_param(name: str, leaf: str) -> str:
    """Return the parameter name of actuator ``name``'s fault ``leaf``."""
    return f'{PREFIX}{name}.{leaf}'


def actuator_fault_specs(names: Sequence[str]) -> list[ParamSpec]:
    """Return the fault parameters of the actuators ``names``."""
    return [dataclasses.replace(spec, name=actuator_param(name, leaf),
                                description=f'fault of {name}: {spec.description}')
            for name in names for leaf, _, spec in ACTUATOR_FAULTS]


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
        f'  fault.<actuator>.{leaf} ({spec.kind}, default {getattr(HEALTHY, attr)!r}): '
        f'{spec.description}' for leaf, attr, spec in ACTUATOR_FAULTS)
    return ('\nPer-actuator faults (<actuator>: an actuator_names entry, e.g. '
            'fault.ipmc_2.open_circuit; changeable at run time; docs/faults.md):\n'
            + per_actuator + '\n')
