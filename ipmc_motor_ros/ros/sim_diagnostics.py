"""sim_node's /diagnostics: the simulator's account and the node's, as key-value pairs.

:func:`simulator_values` reads a :class:`..model.motor.MotorSimulator` (pure: the physics'
own validity figures); :func:`sim_values` adds the run's time, rates and counts
(``sim_run.SimRun``) and the node's pacing, commands and watchdog, each passed in.
``ros/health.py`` judges the result (level and message).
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


#: The order of sim_node's diagnostic values (as they were before the run had a class).
ORDER = (
    'model_config', 'sim_time_s', 'physics_rate_hz', 'publish_rate_hz',
    'real_time_factor_target', 'real_time_factor_achieved', 'real_time_factor_measurable',
    'late_ticks', 'overruns', 'paused', 'commands_received', 'command_age_s', 'watchdog',
    'watchdog_trips', 'watchdog_trip_age_s', 'command_timeout_s', 'voltage_saturated',
    'saturated_ticks', 'applied_voltages_v', 'commands_rejected', 'last_rejection',
    'parameters_refused', 'simulation_errors', 'load_torque_nm', 'rotation_with_load_rad',
    'back_driven', 'penetration_m', 'deepest_penetration_m',
    'peak_compression_euler_ratio', 'peak_stretch_m', 'peak_surface_strain',
    'surface_strain_limit', 'peak_turn_rad', 'contacts_in_force', 'contact_solver_failures',
    'hydration', 'other_clock_publishers', 'physics_stopped', 'faults_injected',
    'commands_in_flight',
)


def sim_values(run: Any, s: Any, now: float, applied: np.ndarray, *, commanded: bool,
               pacer: Any, paused: bool, watchdog: Any, rivals: list[str],
               inputs: Any) -> dict[str, Any]:
    """Return sim_node's diagnostic values at steady time ``now``.

    ``run``: its :class:`..sim_run.SimRun`; ``s``: its settings; ``applied``: the voltages
    applied now, ``commanded`` whether they are the command (False: 0 V, the watchdog
    tripped); ``pacer``, ``watchdog``, ``inputs``: its pieces; ``rivals``: the other
    /clock publishers.
    """
    c = run.count
    values = {
        **run.values(s, now),
        'late_ticks': pacer.late_ticks,
        'overruns': pacer.overruns,
        'paused': paused,
        'commands_received': c.commands,
        'command_age_s': watchdog.age_s(now),
        'watchdog': watchdog.state,
        'watchdog_trips': watchdog.trips,
        'watchdog_trip_age_s': watchdog.trip_age_s,
        'command_timeout_s': s.command_timeout_s,
        'voltage_saturated': bool(c.saturated_now and commanded),
        'saturated_ticks': c.saturated_ticks,
        'applied_voltages_v': ' '.join(f'{x:.4g}' for x in applied),
        'commands_rejected': sum(c.rejected.values()),
        'last_rejection': c.last_rejection,
        'parameters_refused': c.parameters_refused,
        'simulation_errors': c.simulation_errors,
        **simulator_values(run.sim),
        'other_clock_publishers': ' '.join(rivals),
        'faults_injected': inputs.faults_text,
        'commands_in_flight': inputs.delay.in_flight,
    }
    out = {k: values[k] for k in ORDER}
    for kind, cnt in sorted(c.rejected.items()):
        out[f'rejected_{kind}'] = cnt
    return out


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

    def refused(self, reason: str) -> None:
        """Count a refused parameter change."""
        self.parameters_refused += 1
        self.error(reason)

    def error(self, reason: str) -> None:
        """Keep a refusal or failure (the last 20)."""
        self.errors.append(reason)
        del self.errors[:-20]
