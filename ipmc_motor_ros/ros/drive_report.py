"""driver_node's account of its drive: diagnostics, state changes, trajectory start; pure.

:func:`drive_values` are the /diagnostics key-values of a drive and the node's counters
(``ros/health.drive_health`` judges them); :func:`state_change` is the log line of a
drive state entered (an encoder timeout, a stall); :func:`trajectory_start_delay` reads
a trajectory's ``header.stamp`` as joint_trajectory_controller does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..model.trajectory import TrajectoryError

#: The furthest ahead a trajectory's header.stamp may start it (s): beyond is another clock.
MAX_START_DELAY_S = 3600.0


@dataclass
class DriveCounters:
    """What driver_node counts: refused inputs and parameters, saturated ticks, ticks."""

    rejected: dict[str, int] = field(default_factory=dict)     # refused inputs, by kind
    last_rejection: str = ''
    parameters_refused: int = 0
    last_parameter_refusal: str = ''
    saturated: bool = False                # the last published tick was clipped
    saturated_ticks: int = 0
    ticks: int = 0

    def refused(self, reason: str) -> None:
        """Count a refused parameter change."""
        self.parameters_refused += 1
        self.last_parameter_refusal = reason

    def reject(self, kind: str, reason: str) -> None:
        """Count a refused input of ``kind``."""
        self.rejected[kind] = self.rejected.get(kind, 0) + 1
        self.last_rejection = reason


def _or_none(x: float | None) -> Any:
    return 'none' if x is None else x


def drive_values(drive: Any, settings: Any, counters: DriveCounters, *, state: str,
                 rate_hz: float, encoder_age_s: float, last_u: Any) -> dict[str, Any]:
    """Return the diagnostic values of ``drive`` (a MotorDrive) run with ``settings``."""
    c = counters
    values = {
        'mode': settings.mode, 'command': settings.command,
        'enabled': drive.enabled,
        'state': state,
        'control_rate_hz': rate_hz,
        'velocity_command_radps': _or_none(drive.speed_command),
        'position_command_rad': _or_none(drive.position_command),
        'open_loop_angle_rad': drive.open_loop_angle(),
        'trajectory': 'following' if drive.trajectory is not None else 'none',
        'stalled': drive.stalled,
        'stall_timeout_s': settings.stall_timeout_s,
        'tracking_error_rms_rad': drive.tracking.rms_rad,
        'tracking_error_max_rad': drive.tracking.max_abs_rad,
        'encoder_age_s': encoder_age_s,
        'voltage_saturated': c.saturated,
        'saturated_ticks': c.saturated_ticks,
        'phase_voltages_v': ' '.join(f'{x:.4g}' for x in last_u),
        'commands_rejected': sum(c.rejected.values()),
        'last_rejection': c.last_rejection,
        'parameters_refused': c.parameters_refused,
        'last_parameter_refusal': c.last_parameter_refusal,
        'model_config': drive.config.name,
    }
    for kind, cnt in sorted(c.rejected.items()):
        values[f'rejected_{kind}'] = cnt
    return values


def state_change(before: str, drive: Any, settings: Any) -> tuple[str, str]:
    """Return ``(level, line)`` for a drive state just entered, or ('', '') for none."""
    now = drive.state
    if now == before:
        return '', ''
    if now == 'encoder timed out':
        return 'warn', (f'no encoder reading for {settings.encoder_timeout_s:g} s; applying '
                        '0 V')
    if now == 'stalled':
        return 'error', (
            f'stalled: the rotor gained less than a quarter stage toward its target in '
            f'{settings.stall_timeout_s:g} s (at {drive.encoder[0]:.4g} rad, target '
            f'{drive.stalled_target_rad:.4g} rad); holding there, not pushing on, until a '
            'new command, a parameter change or ~/enable')
    return '', ''


def trajectory_start_delay(stamp_s: float, now_s: float) -> tuple[float, str]:
    """Return how long from now a trajectory stamped ``stamp_s`` starts, and a note.

    As joint_trajectory_controller reads ``header.stamp``: 0 starts on arrival, a stamp
    already past starts now (noted), one more than MAX_START_DELAY_S ahead is refused
    (TrajectoryError: a stamp on another clock).
    """
    if stamp_s == 0.0:
        return 0.0, ''
    delay = stamp_s - now_s
    if delay > MAX_START_DELAY_S:
        raise TrajectoryError(f'header.stamp is {delay:.3g} s ahead of this node\'s clock '
                              f'(more than {MAX_START_DELAY_S:g} s: a stamp on another '
                              'clock? use_sim_time differs; 0 starts on arrival)')
    if delay < 0.0:
        return 0.0, f'trajectory stamped {-delay:.3g} s ago: starting now'
    return delay, ''
