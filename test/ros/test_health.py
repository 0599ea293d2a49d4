"""The nodes' diagnostics level and message from their values, rule by rule (no DDS)."""

import pytest

from ipmc_motor_ros.ros import conversions as conv
from ipmc_motor_ros.ros.health import drive_health, sim_health

HEALTHY = {'watchdog': 'ok', 'voltage_saturated': False, 'real_time_factor_target': 1.0,
           'real_time_factor_achieved': 1.0, 'paused': False, 'simulation_errors': 0,
           'deepest_penetration_m': 1e-9, 'contact_solver_failures': 0,
           'peak_compression_euler_ratio': 0.05, 'commands_rejected': 0,
           'peak_surface_strain': 0.0007, 'surface_strain_limit': 0.00118,
           'peak_turn_rad': 0.2,
           'other_clock_publishers': '', 'physics_stopped': ''}


def health(**changes):
    return sim_health({**HEALTHY, **changes}, penetration_limit_m=1e-6)


def test_healthy_is_ok():
    assert health() == (conv.DIAG_OK, 'ok')


@pytest.mark.parametrize('changes, words', [
    ({'watchdog': 'timed out'}, 'watchdog: timed out'),
    ({'watchdog': 'no command yet'}, 'watchdog: no command yet'),
    ({'voltage_saturated': True}, 'voltage saturated'),
    ({'real_time_factor_achieved': 0.85}, 'real-time factor 0.85 < 1'),
    ({'deepest_penetration_m': 1e-6}, 'contact: penetration 1.00 um, 0 failed solves'),
    ({'contact_solver_failures': 2}, '2 failed solves'),
    ({'peak_compression_euler_ratio': 8.2},
     '8.2 x its clamped-free Euler load (it buckles unless its tip is held)'),
    ({'peak_turn_rad': 3.2}, 'a strip turned 183 deg end to end: it may touch itself'),
    ({'peak_surface_strain': 0.0015, 'surface_strain_limit': 0.00118},
     'electrode strain 0.15 % beyond the identified 0.118 %'),
    ({'back_driven': True, 'rotation_with_load_rad': 3.2},
     'back-driven: the load torque turned the rotor 3.2 rad its way in 10 s'),
    ({'other_clock_publishers': '/motor2/sim_node'},
     '/clock also published by /motor2/sim_node: two time bases'),
    ({'faults_injected': 'ipmc_2: open circuit; encoder: frozen'},
     'faults injected: ipmc_2: open circuit; encoder: frozen'),
])
def test_each_warning(changes, words):
    level, message = health(**changes)
    assert level == conv.DIAG_WARN and words in message


def test_a_factor_too_small_to_measure_in_a_second_is_not_judged():
    assert health(real_time_factor_target=1e-300, real_time_factor_achieved=0.0,
                  real_time_factor_measurable=False) == (conv.DIAG_OK, 'ok')
    level, _ = health(real_time_factor_target=0.5, real_time_factor_achieved=0.1,
                      real_time_factor_measurable=True)
    assert level == conv.DIAG_WARN


def test_errors_and_what_is_not_a_problem():
    assert health(simulation_errors=3) == (conv.DIAG_ERROR, '3 simulation errors')
    assert health(physics_stopped='rotor speed 1e9 rad/s is beyond 15 rad/s') == (
        conv.DIAG_ERROR, 'physics stopped: rotor speed 1e9 rad/s is beyond 15 rad/s (~/reset)')
    # a slow real-time factor while paused, or at full speed (target 0), is no warning
    assert health(paused=True, real_time_factor_achieved=0.0) == (conv.DIAG_OK, 'paused')
    assert health(real_time_factor_target=0.0, real_time_factor_achieved=30.0)[0] == (
        conv.DIAG_OK)
    # rejected commands are news only when nothing worse is
    assert health(commands_rejected=4) == (conv.DIAG_OK, '4 commands rejected')
    assert health(commands_rejected=4, voltage_saturated=True) == (
        conv.DIAG_WARN, 'voltage saturated')
    # the ratio just at the Euler load, the penetration just below the limit: no warning
    assert health(peak_compression_euler_ratio=1.0, deepest_penetration_m=0.99e-6)[0] == (
        conv.DIAG_OK)


DRIVE_OK = {'state': 'running', 'voltage_saturated': False, 'commands_rejected': 0}


def test_drive_health_rules():
    assert drive_health(DRIVE_OK) == (conv.DIAG_OK, 'running')
    for state in ('waiting for encoder', 'encoder timed out'):
        assert drive_health({**DRIVE_OK, 'state': state}) == (conv.DIAG_WARN, state)
    assert drive_health({**DRIVE_OK, 'state': 'disabled'}) == (conv.DIAG_OK, 'disabled')
    assert drive_health({**DRIVE_OK, 'voltage_saturated': True}) == (
        conv.DIAG_WARN, 'running; voltage saturated')
    assert drive_health({**DRIVE_OK, 'commands_rejected': 2}) == (
        conv.DIAG_OK, 'running; 2 commands rejected')
    level, message = drive_health({**DRIVE_OK, 'state': 'stalled', 'stalled': True,
                                   'stall_timeout_s': 10.0})
    assert level == conv.DIAG_ERROR
    assert message == 'stalled: no progress toward the target in 10 s; holding there ' \
                      'until a new command, a parameter change or ~/enable'
