"""The nodes' health: a diagnostics level and message from the facts each reports.

Plain logic over the diagnostics' values (no DDS), so that every rule is unit-tested
without a node. Levels as ``diagnostic_msgs/DiagnosticStatus`` (``conversions.DIAG_*``).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..model.limits import SELF_CONTACT_TURN_RAD
from ..model.scales import BACK_DRIVE_WINDOW_S
from .conversions import DIAG_ERROR as ERROR
from .conversions import DIAG_OK as OK
from .conversions import DIAG_WARN as WARN


def sim_health(values: Mapping[str, Any], *, penetration_limit_m: float) -> tuple[int, str]:
    """Return ``(level, message)`` for sim_node's diagnostics ``values``.

    WARN: the watchdog timed out or no command came yet; the applied voltages are
    saturated; the real-time factor is below 90 % of a positive target (not while paused,
    nor at a factor so small that a second of wall time holds fewer than 5 ticks);
    a penetration at the limit or a failed contact solve; a strip beyond its clamped-free
    Euler load (it buckles unless its tip is held); the electrodes strained beyond the
    identified range; a strip's tangent turned so far that it could touch itself;
    another node publishing /clock beside this one; the load torque turning the rotor its
    way by a stage or more within ``BACK_DRIVE_WINDOW_S`` (it overpowers the drive);
    faults injected (``fault.*`` parameters, named).
    ERROR: the physics stopped on an implausible state; simulation errors. Rejected
    commands are mentioned when nothing else is.
    """
    level, msgs = OK, []

    def warn(text: str) -> None:
        nonlocal level
        level = max(level, WARN)
        msgs.append(text)

    if values['watchdog'] in ('timed out', 'no command yet'):
        warn(f"watchdog: {values['watchdog']}")
    if values['voltage_saturated']:
        warn('voltage saturated')
    target, rtf = values['real_time_factor_target'], values['real_time_factor_achieved']
    if (not values['paused'] and not values.get('physics_stopped') and target > 0
            and values.get('real_time_factor_measurable', True) and rtf < 0.9 * target):
        warn(f'real-time factor {rtf:.3g} < {target:g}')
    if values.get('physics_stopped'):     # first: the news that matters
        level = ERROR
        msgs.insert(0, f"physics stopped: {values['physics_stopped']} (~/reset)")
    if values['simulation_errors']:
        level = ERROR
        msgs.append(f"{values['simulation_errors']} simulation errors")
    if values['paused']:
        msgs.append('paused')
    deepest, failures = values['deepest_penetration_m'], values['contact_solver_failures']
    if deepest >= penetration_limit_m or failures:
        warn(f'contact: penetration {deepest * 1e6:.2f} um, {failures} failed solves')
    ratio = values['peak_compression_euler_ratio']
    if ratio > 1.0:
        warn(f'a strip carried {ratio:.1f} x its clamped-free Euler load (it buckles unless '
             'its tip is held)')
    turn = values.get('peak_turn_rad', 0.0)
    if turn >= SELF_CONTACT_TURN_RAD:
        warn(f'a strip turned {math.degrees(turn):.0f} deg end to end: it may touch itself '
             '(no self-contact is modelled)')
    strain, limit = values['peak_surface_strain'], values['surface_strain_limit']
    if strain > limit:
        warn(f'electrode strain {strain * 100:.3g} % beyond the identified {limit * 100:.3g} %'
             ' (the model extrapolates)')
    if values.get('back_driven'):
        turned = values['rotation_with_load_rad']
        warn(f'back-driven: the load torque turned the rotor {turned:.3g} rad its way in '
             f'{BACK_DRIVE_WINDOW_S:g} s (it exceeds the pull-out torque)')
    if values.get('faults_injected'):
        warn(f"faults injected: {values['faults_injected']}")
    if values.get('other_clock_publishers'):
        warn(f"/clock also published by {values['other_clock_publishers']}: two time bases")
    if values['commands_rejected'] and level == OK:
        msgs.append(f"{values['commands_rejected']} commands rejected")
    return level, '; '.join(msgs) or 'ok'


def drive_health(values: Mapping[str, Any]) -> tuple[int, str]:
    """Return ``(level, message)`` for driver_node's diagnostics ``values``.

    The message starts with the drive's state. WARN: waiting for an encoder or it timed
    out (closed loop); the output saturated. ERROR: stalled (the closed loop found no
    progress toward its target, and holds where it is). Rejected commands are mentioned
    when nothing else is. (A node refused at start does not run: no diagnostics for that.)
    """
    level, msgs = OK, [str(values['state'])]
    if values['state'] in ('encoder timed out', 'waiting for encoder'):
        level = WARN
    if values.get('stalled'):
        level = ERROR
        msgs[0] = (f"stalled: no progress toward the target in {values['stall_timeout_s']:g} s;"
                   ' holding there until a new command, a parameter change or ~/enable')
    if values['voltage_saturated']:
        level = max(level, WARN)
        msgs.append('voltage saturated')
    if values['commands_rejected'] and level == OK:
        msgs.append(f"{values['commands_rejected']} commands rejected")
    return level, '; '.join(msgs)
