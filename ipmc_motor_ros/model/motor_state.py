"""The motor's state snapshot and energy ledger (plain values, SI units)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import SimulationError

# ---------------------------------------------------------------------------------------
# State
# ---------------------------------------------------------------------------------------


STATE_SCALARS = ('time_s', 'rotor_angle_rad', 'rotor_speed_radps', 'rotor_torque_nm',
                  'load_torque_nm')
STATE_ARRAYS = ('input_voltage_v', 'current_a', 'polymer_voltage_v', 'curvature_1pm',
                 'tip_deflection_m', 'tip_velocity_mps', 'contact_force_n')


class MotorState(tuple[Any, ...]):
    """A snapshot of the whole motor (SI units; arrays have one entry per actuator).

    Immutable (a tuple underneath); the arrays are views of the snapshot's own (7, N) copy,
    never of the simulator's buffers (read-only when built by the constructor). Built in
    well under a microsecond from the simulator's buffers, which matters at one ``step``
    per simulated millisecond; an array view is made only when its attribute is read.

    Scalars: ``time_s``, ``rotor_angle_rad`` (unwrapped), ``rotor_speed_radps``,
    ``rotor_torque_nm`` (contact torque on the rotor), ``load_torque_nm``. Arrays:
    ``input_voltage_v``, ``current_a``, ``polymer_voltage_v``, ``curvature_1pm``,
    ``tip_deflection_m``, ``tip_velocity_mps``, ``contact_force_n``.
    """

    __slots__ = ()

    def __new__(cls, time_s: float, rotor_angle_rad: float, rotor_speed_radps: float,
                rotor_torque_nm: float, load_torque_nm: float, input_voltage_v: Any,
                current_a: Any, polymer_voltage_v: Any, curvature_1pm: Any,
                tip_deflection_m: Any, tip_velocity_mps: Any,
                contact_force_n: Any) -> 'MotorState':
        """Build a state from its fields (the arrays are copied, read-only)."""
        rows = np.array([input_voltage_v, current_a, polymer_voltage_v, curvature_1pm,
                         tip_deflection_m, tip_velocity_mps, contact_force_n], dtype=np.float64)
        if rows.ndim != 2:
            raise SimulationError('MotorState arrays must all have one entry per actuator')
        rows.flags.writeable = False
        return tuple.__new__(cls, (float(time_s), float(rotor_angle_rad),
                                   float(rotor_speed_radps), float(rotor_torque_nm),
                                   float(load_torque_nm), rows))

    def __getnewargs__(self) -> tuple[Any, ...]:
        """Return the constructor arguments (pickle, copy)."""
        return (*self[:5], *self[5])

    time_s = property(lambda self: self[0], doc='simulated time (s)')
    rotor_angle_rad = property(lambda self: self[1], doc='rotor angle, unwrapped (rad)')
    rotor_speed_radps = property(lambda self: self[2], doc='rotor speed (rad/s)')
    rotor_torque_nm = property(lambda self: self[3], doc='contact torque on the rotor (N m)')
    load_torque_nm = property(lambda self: self[4], doc='external load torque (N m)')
    input_voltage_v = property(lambda self: self[5][0], doc='applied voltage per actuator (V)')
    current_a = property(lambda self: self[5][1], doc='current per actuator (A)')
    polymer_voltage_v = property(lambda self: self[5][2], doc='polymer potential (V)')
    curvature_1pm = property(lambda self: self[5][3], doc='free curvature (1/m)')
    tip_deflection_m = property(lambda self: self[5][4], doc='tip deflection (m)')
    tip_velocity_mps = property(lambda self: self[5][5], doc='tip velocity (m/s)')
    contact_force_n = property(lambda self: self[5][6], doc='tip contact force (N)')

    def as_dict(self) -> dict[str, Any]:
        """Return the fields as a dict (arrays as views of the snapshot's copy)."""
        return {name: getattr(self, name) for name in (*STATE_SCALARS, *STATE_ARRAYS)}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MotorState):
            return NotImplemented
        return tuple.__eq__(self[:5], other[:5]) and np.array_equal(self[5], other[5])

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        fields = ', '.join(f'{n}={v!r}' for n, v in self.as_dict().items())
        return f'MotorState({fields})'


_new_state = tuple.__new__


@dataclass
class EnergyLedger:
    """Energies accumulated since the last reset (J).

    Electrical port: ``electrical_input_j`` = ``electrical_stored_j`` + ``resistive_loss_j``
    + ``leakage_loss_j``. Mechanical side: the strips deliver ``strip_work_j`` at their
    contacts; of it the rotor receives ``contact_work_j`` (= kinetic + ``friction_loss_j`` +
    ``load_work_j`` + the implicit integrator's own dissipation) and ``contact_loss_j`` is
    lost at the contacts (Coulomb slip between strip and tooth, and the perfectly inelastic
    impacts of the position-level contact). The paper's actuator model is one-way (charge
    drives curvature; the circuit feels no back e.m.f.), so ``strip_work_j`` is not drawn
    from the electrical port: it is an input of its own.
    """

    electrical_input_j: float
    electrical_stored_j: float
    resistive_loss_j: float
    leakage_loss_j: float
    contact_work_j: float
    rotor_kinetic_j: float
    friction_loss_j: float
    load_work_j: float
    strip_work_j: float = 0.0
    contact_loss_j: float = 0.0
