"""The drive in the loop without ROS: what sim_node and driver_node do together, ticked.

:func:`run_closed_loop` steps a :class:`.motor.MotorSimulator` and a
:class:`.drive.MotorDrive` as the two nodes do: every control tick the encoder is read
(through its faults), the drive computes the phase voltages from the reading and its age,
the command path delivers them (with its delay), and the motor advances the tick in
physics substeps with them held. Faults are injected at their times
(:class:`.faults.TimedFault`). Deterministic: no wall clock.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .faults import CommandDelay, FaultyEncoder, TimedFault


def run_closed_loop(sim: Any, drive: Any, encoder: Any, t_end_s: float, tick_s: float = 0.01,
                    substeps: int = 10, timed: Sequence[TimedFault] = ()
                    ) -> dict[str, np.ndarray]:
    """Run the loop for ``t_end_s``; return per-tick arrays.

    Keys: ``time_s``, ``rotor_angle_rad`` (the truth), ``encoder_angle_rad`` (NaN when the
    encoder gave nothing), ``drive_state`` (object: :attr:`.drive.MotorDrive.state`),
    ``phase_voltages_v`` (n, N: as applied, after the delay), ``penetration_m``.
    """
    events = sorted(timed, key=lambda f: f.at_s)
    n = int(round(t_end_s / tick_s))
    dt = tick_s / substeps
    faults = sim.faults
    reader = FaultyEncoder(encoder, faults.encoder, seed=encoder.seed + 1)
    path = CommandDelay(faults.command_delay_s, np.zeros(sim.n_actuators))
    out = {'time_s': np.empty(n), 'rotor_angle_rad': np.empty(n),
           'encoder_angle_rad': np.empty(n), 'drive_state': np.empty(n, dtype=object),
           'phase_voltages_v': np.empty((n, sim.n_actuators)), 'penetration_m': np.empty(n)}
    last_read = None
    e = 0
    state = sim.state
    for i in range(n):
        t = sim.time_s
        while e < len(events) and events[e].at_s <= t + 1e-9:
            faults = events[e].apply(faults)
            sim.set_faults(faults)
            reader.set_fault(faults.encoder)
            path.set_delay(faults.command_delay_s)
            e += 1
        got = reader.read(state.rotor_angle_rad, t)
        if got is not None:
            drive.encoder = got
            last_read = t
        age = None if last_read is None else t - last_read
        path.send(t, drive.voltages(t, age))
        u = np.ascontiguousarray(path.at(t), dtype=float)
        state = sim.advance(dt, substeps, u)
        out['time_s'][i] = sim.time_s
        out['rotor_angle_rad'][i] = state.rotor_angle_rad
        out['encoder_angle_rad'][i] = math.nan if got is None else got[0]
        out['drive_state'][i] = drive.state
        out['phase_voltages_v'][i] = u
        out['penetration_m'][i] = sim.penetration_m
    return out
