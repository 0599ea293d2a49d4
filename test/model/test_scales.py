"""The motor's own scales (model/scales): blocking torque, load limit, plausible states."""

import math

import numpy as np
import pytest
from motor_yaml import motor_yaml

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model.errors import ConfigError, SimulationError
from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.model.motor_state import MotorState
from ipmc_motor_ros.model.scales import (
    PLAUSIBILITY_MARGIN,
    BackDrive,
    blocking_torque_nm,
    implausible,
    load_torque_limit_nm,
    state_limits,
)


@pytest.fixture(scope='module')
def config():
    return load_motor_config('paper_stepping')


def test_blocking_torque_by_hand(config):
    # eq (3) moment at the DC polymer voltage of 2.5 V; a cantilever under a uniform moment
    # M has tip deflection M L^2 / (2 EI), a tip force F gives F L^3 / (3 EI): F = 3M / 2L
    p = config.actuator
    v_ss = act.steady_polymer_voltage_v(2.5, p)
    assert (2.5 - v_ss) / p.resistance_ohm == pytest.approx(
        float(act.leakage_current_a(v_ss, p)), rel=1e-9)              # the DC balance
    m = float(act.bending_moment_nm(v_ss, p))
    ei = p.bending_stiffness_nm2
    length = p.geometry.length_m
    force = 3.0 * m / (2.0 * length)
    assert force * length ** 3 / (3 * ei) == pytest.approx(m * length ** 2 / (2 * ei))
    torque = 4 * force * config.rotor.tooth_tip_radius_m
    assert blocking_torque_nm(config) == pytest.approx(torque, rel=1e-12)
    assert 1e-5 < torque < 2e-5                      # 1.44e-5 N m: 100 x the pull-out torque
    assert load_torque_limit_nm(config) == blocking_torque_nm(config)
    assert blocking_torque_nm(config, 1.0) < blocking_torque_nm(config)


def test_a_load_beyond_the_blocking_torque_is_refused(config, tmp_path):
    limit = load_torque_limit_nm(config)
    sim = MotorSimulator(config)
    sim.load_torque_nm = 0.99 * limit
    with pytest.raises(SimulationError, match='blocking torque'):
        sim.load_torque_nm = 1.01 * limit
    with pytest.raises(SimulationError, match='blocking torque'):
        sim.load_torque_nm = -1e-4
    path = motor_yaml(tmp_path / 'heavy.yaml',
                      lambda d: d['rotor'].update(load_torque_nm=1e-4))
    with pytest.raises(ConfigError, match=r'rotor.load_torque_nm = 0.0001 is beyond'):
        load_motor_config(str(path))


def state(speed=0.0, tip=0.0, angle=0.0):
    z = np.zeros(4)
    return MotorState(1.0, angle, speed, 0.0, 0.0, z, z, z, z, z + tip, z, z)


def test_plausible_states(config):
    limits = state_limits(config, 0.0)
    # the terminal speed of the rotor under every strip's torque against its friction
    terminal = blocking_torque_nm(config) / config.rotor_dynamics.viscous_friction_nms
    assert limits.max_speed_radps == pytest.approx(PLAUSIBILITY_MARGIN * terminal)
    assert implausible(state(speed=0.9), limits) == ''          # the paper drive's peak
    assert implausible(state(speed=-1.01 * limits.max_speed_radps), limits).startswith(
        'rotor speed')
    assert implausible(state(tip=0.4), limits).startswith('a strip tip moved 0.4 m')
    assert implausible(state(angle=math.nan), limits) == 'the state is not finite'
    # a load raises the speed a back-driven rotor can plausibly reach
    assert state_limits(config, 1e-5).max_speed_radps > limits.max_speed_radps


def test_the_papers_drive_stays_plausible(config):
    from ipmc_motor_ros.model.drive import OpenLoopDrive
    sim = MotorSimulator(config)
    limits = state_limits(config, 0.0)
    u = OpenLoopDrive.from_config(config).series(5000, config.time_step_s)
    for k in range(0, 5000, 100):
        sim.advance(config.time_step_s, 100, u[k])
        assert implausible(sim.state, limits) == ''


def test_back_drive_is_the_rotation_the_loads_way_over_the_window():
    bd = BackDrive(window_s=10.0)
    assert bd.update(0.0, 0.0, 1e-6) == 0.0
    assert bd.update(5.0, -2.0, 1e-6) == 2.0        # a positive load pushes to negative
    assert bd.update(5.0, -2.0, -1e-6) == 0.0       # the other load: against it
    assert bd.update(5.0, -2.0, 0.0) == 0.0         # no load, nothing drives
    bd.update(15.0, -3.0, 1e-6)
    assert bd.update(20.0, -3.0, 1e-6) == pytest.approx(1.0)  # the window: since t = 5 s
    assert bd.update(1.0, 0.0, 1e-6) == 0.0         # time went back (a reset): forgotten


def test_back_driven_holds_for_a_window_after_the_last_stage():
    bd = BackDrive(window_s=10.0)
    assert bd.driven(0.0, 0.0, 1e-6, 1.0) == (0.0, False)
    assert bd.driven(5.0, -1.5, 1e-6, 1.0) == (1.5, True)
    assert bd.driven(8.0, -1.5, 1e-6, 1.0) == (1.5, True)
    turned, back = bd.driven(15.5, -1.55, 1e-6, 1.0)  # a slow window (stick-slip)
    assert turned < 1.0 and back                      # within 10 s of the last stage
    assert bd.driven(30.0, -1.6, 1e-6, 1.0)[1] is False


def test_a_load_the_drive_holds_is_not_back_driving_and_a_larger_one_is(config):
    """Run the paper's open-loop drive 3 periods under a small and a large load.

    Below its pull-out torque (0.3 % of the blocking torque, benchmarks/bench_motor.py)
    the rotor steps on; at 30 % of the blocking torque the load turns it backwards by many
    stages.
    """
    from ipmc_motor_ros.model.characterize import run_open_loop
    sim = MotorSimulator(config)
    lim = load_torque_limit_nm(config)
    worst = {}
    for frac in (0.001, 0.3):
        tr = run_open_loop(sim, config.drive.period_s, 3, frac * lim)
        bd = BackDrive()
        worst[frac] = max(bd.update(t, a, frac * lim) for t, a in
                          zip(tr['time_s'][::500], tr['rotor_angle_rad'][::500]))
    assert worst[0.001] < 0.05 * config.stage_angle_rad
    assert worst[0.3] > 5 * config.stage_angle_rad
