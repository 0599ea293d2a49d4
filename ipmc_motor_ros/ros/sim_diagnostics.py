"""sim_node's /diagnostics: the simulator's account and the node's, as key-value pairs.

:func:`simulator_values` reads a :class:`..model.motor.MotorSimulator` (pure: the
physics' own validity figures); :func:`sim_values` adds the node's pacing, commands,
watchdog and :class:`Counters`. ``ros/health.py`` judges the result (level and message).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


def simulator_values(sim: Any) -> dict[str, Any]:
    """Return what the simulator says of its run: contact, penetration, strain, hydration."""
    contact = sim.contact_stats
    return {
        'penetration_m': sim.penetration_m,
        'deepest_penetration_m': sim.deepest_penetration_m,
        'peak_compression_euler_ratio': sim.peak_compression_n / sim.euler_load_n,
        'peak_stretch_m': sim.peak_stretch_m,
        'peak_surface_strain': sim.peak_surface_strain,
        'surface_strain_limit': sim.surface_strain_limit,
        'peak_turn_rad': sim.peak_turn_rad,
        'contacts_in_force': contact['active_contacts'],
        'contact_solver_failures': contact['solver_failures'],
        'hydration': ' '.join(f'{x:.4g}' for x in sim.hydration),
    }


def sim_values(node: Any, now: float, applied: np.ndarray) -> dict[str, Any]:
    """Return sim node ``node``'s diagnostic values at steady time ``now``.

    ``applied``: the voltages applied now (the command, or 0 V when the watchdog tripped).
    """
    n = node
    s = n.settings
    c = n._count
    with_load, back_driven = n._back_drive.driven(
        n.sim_time_s, n._state.rotor_angle_rad, s.load_torque_nm,
        n._sim.config.stage_angle_rad)
    n._rate_sim.count = n._sim_total
    values = {
        'model_config': n._sim.config.name,
        'sim_time_s': n.sim_time_s,
        'physics_rate_hz': n._rate_steps.read(now),
        'publish_rate_hz': n._rate_ticks.read(now),
        'real_time_factor_target': s.real_time_factor,
        'real_time_factor_achieved': n._rate_sim.read(now),
        # (judged only where a diagnostics second holds a few ticks: at 1e-6 a tick
        # comes every few hours, and its absence from one second says nothing)
        'real_time_factor_measurable': s.real_time_factor * s.publish_rate_hz >= 5.0,
        'late_ticks': n._pacer.late_ticks,
        'overruns': n._pacer.overruns,
        'paused': n._paused,
        'commands_received': c.commands,
        'command_age_s': n._watchdog.age_s(now),
        'watchdog': n._watchdog.state,
        'watchdog_trips': n._watchdog.trips,
        'watchdog_trip_age_s': n._watchdog.trip_age_s,
        'command_timeout_s': s.command_timeout_s,
        'voltage_saturated': bool(c.saturated_now and applied is n._cmd),
        'saturated_ticks': c.saturated_ticks,
        'applied_voltages_v': ' '.join(f'{x:.4g}' for x in applied),
        'commands_rejected': sum(c.rejected.values()),
        'last_rejection': c.last_rejection,
        'parameters_refused': c.parameters_refused,
        'simulation_errors': c.simulation_errors,
        'load_torque_nm': s.load_torque_nm,
        'rotation_with_load_rad': with_load,
        'back_driven': back_driven,
        **simulator_values(n._sim),
        'other_clock_publishers': ' '.join(n._sim_clock.rivals()),
        'physics_stopped': n._stopped,
        'faults_injected': n._inputs.faults_text,
        'commands_in_flight': n._inputs.delay.in_flight,
    }
    for kind, cnt in sorted(c.rejected.items()):
        values[f'rejected_{kind}'] = cnt
    return values


@dataclass
class Counters:
    """What sim_node counts between starts: commands, refusals, saturation, errors."""

    commands: int = 0                     # valid phase_voltages received
    rejected: dict[str, int] = field(default_factory=dict)    # refused, by kind
    last_rejection: str = ''
    saturated_now: bool = False           # the last command was clipped to max_voltage
    saturated_ticks: int = 0
    simulation_errors: int = 0
    parameters_refused: int = 0
    errors: list[str] = field(default_factory=list)           # the last 20 refusals

    def reject(self, kind: str, reason: str) -> None:
        """Count a refused command of ``kind``."""
        self.rejected[kind] = self.rejected.get(kind, 0) + 1
        self.last_rejection = reason

    def error(self, reason: str) -> None:
        """Keep a refusal or failure (the last 20)."""
        self.errors.append(reason)
        del self.errors[:-20]
