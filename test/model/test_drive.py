"""The drive electronics without ROS, and the motor YAML as the one source of its settings.

MotorDrive's command handling, enable and encoder timeout; the drive: section's checks.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from motor_yaml import motor_yaml

from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model.errors import ConfigError
from ipmc_motor_ros.model.motor import load_motor_config


@pytest.fixture(scope='module')
def cfg():
    return load_motor_config('paper_stepping')


def settings(cfg, **kw):
    base = dict(mode='open_loop', command='velocity', direction=1, ramp_s=0.0,
                encoder_timeout_s=0.5)
    base.update(kw)
    return dr.DriveSettings.from_config(cfg, **base)


def run(drive, t0, t1, dt=0.01, age=0.0):
    return np.array([drive.voltages(t, age) for t in np.arange(t0, t1, dt)])


def test_no_command_is_the_papers_drive(cfg):
    d = dr.MotorDrive(cfg, settings(cfg))
    ref = dr.OpenLoopDrive.from_config(cfg)
    for t in (0.0, 0.7, 3.1, 9.9, 12.5, 20.0):
        np.testing.assert_allclose(d.voltages(t), ref.voltages(t), atol=1e-12)
    assert d.state == 'running'
    # dead reckoning: two stages per period
    assert d.open_loop_angle() == pytest.approx(2 * cfg.stage_angle_rad * 20.0 / 12.5)


def test_velocity_command_sets_the_stepping_rate_and_direction(cfg):
    d = dr.MotorDrive(cfg, settings(cfg))
    paper = 2 * cfg.stage_angle_rad / cfg.drive.period_s
    assert d.set_velocity(paper / 2) == ''                 # half the paper's speed
    d.voltages(0.0)
    d.voltages(10.0)
    assert d.open_loop_angle() == pytest.approx(paper / 2 * 10.0)
    # backwards: the phase order reverses (eq 7 played backwards in time)
    d.set_velocity(-paper / 2)
    u_back = d.voltages(10.01)
    ref = dr.OpenLoopDrive.from_config(cfg, direction=-1)
    t_eff = d.open_loop_angle() / cfg.stage_angle_rad * 0.5 * cfg.drive.period_s
    np.testing.assert_allclose(u_back, ref.voltages(t_eff), atol=1e-12)
    # faster than min_period allows: limited, with a warning that says so
    warning = d.set_velocity(10 * paper)
    assert 'limited' in warning and 'min_period' in warning
    a0 = d.open_loop_angle()
    d.voltages(20.01)
    top = 2 * cfg.stage_angle_rad / cfg.drive.min_period_s
    assert (d.open_loop_angle() - a0) / 10.0 == pytest.approx(top)
    d.set_velocity(0.0)
    a0 = d.open_loop_angle()
    d.voltages(30.0)
    assert d.open_loop_angle() == a0                       # stopped


def test_position_command_stops_at_a_stage_boundary_with_zero_volts(cfg):
    d = dr.MotorDrive(cfg, settings(cfg, command='position'))
    d.set_position(3.2 * cfg.stage_angle_rad)              # nearest boundary: 3 stages
    u = run(d, 0.0, 40.0)
    assert d.open_loop_angle() == pytest.approx(3 * cfg.stage_angle_rad)
    np.testing.assert_allclose(u[-1], 0.0, atol=1e-12)    # eq 7 at a boundary: 0 V
    # a velocity command is kept but not applied in position mode
    assert d.set_velocity(0.1) == '' and d.open_loop_angle() == pytest.approx(
        3 * cfg.stage_angle_rad)


def test_disable_holds_the_phase_and_resumes_there(cfg):
    d = dr.MotorDrive(cfg, settings(cfg))
    d.voltages(0.0)
    u_before = d.voltages(2.0)
    d.enabled = False
    assert not np.any(run(d, 2.01, 5.0)) and d.state == 'disabled'
    assert not np.any(d.voltages(5.0))
    d.enabled = True                       # the 3 s disabled did not advance the phase
    np.testing.assert_allclose(d.voltages(5.0), u_before, atol=1e-12)


def test_period_change_keeps_the_waveform_point(cfg):
    d = dr.MotorDrive(cfg, settings(cfg))
    d.voltages(0.0)
    u = d.voltages(4.0)
    d.configure(settings(cfg, period_s=20.0))
    np.testing.assert_allclose(d.voltages(4.0), u, atol=1e-12)   # no jump
    a0 = d.open_loop_angle()
    d.voltages(14.0)
    assert d.open_loop_angle() - a0 == pytest.approx(cfg.stage_angle_rad)  # 20 s period


def test_closed_loop_waits_runs_and_times_out(cfg):
    d = dr.MotorDrive(cfg, settings(cfg, mode='closed_loop', command='position'))
    assert not np.any(d.voltages(0.0)) and d.state == 'waiting for encoder'
    d.encoder = (0.0, 0.0)
    d.set_position(2 * cfg.stage_angle_rad)
    u = d.voltages(0.01, encoder_age_s=0.0)
    assert d.state == 'running' and np.max(np.abs(u)) == pytest.approx(cfg.drive.amplitude_v)
    assert not np.any(d.voltages(0.02, encoder_age_s=0.6))
    assert d.state == 'encoder timed out'
    d.voltages(0.03, encoder_age_s=0.0)
    assert d.state == 'running'


def test_a_stall_is_no_progress_toward_the_target_for_the_timeout():
    s = dr.StallDetector(timeout_s=2.0, progress_rad=0.1)
    assert not s.update(0.0, 0.0, 1.0)                 # the watch starts
    assert not s.update(1.9, 0.09, 1.0)                # less than the progress, in time
    assert s.update(2.0, 0.09, 1.0)                    # 2 s without 0.1 rad: stalled
    s.reset()
    assert not s.update(3.0, 0.0, 1.0)
    assert not s.update(4.5, 0.1, 1.0)                 # progress: the watch restarts
    assert not s.update(6.4, 0.15, 1.0) and s.update(6.5, 0.15, 1.0)
    assert not s.update(7.0, 0.95, 1.0)                # at the target: nothing to push for
    assert not s.update(99.0, 0.95, 1.0)
    off = dr.StallDetector(timeout_s=0.0, progress_rad=0.1)
    assert not off.update(0.0, 0.0, 1.0) and not off.update(1e6, 0.0, 1.0)


def test_a_stalled_closed_loop_holds_where_it_is_until_a_new_command(cfg):
    d = dr.MotorDrive(cfg, settings(cfg, mode='closed_loop', command='position',
                                    stall_timeout_s=5.0))
    d.encoder = (0.0, 0.0)                             # a rotor that never moves
    target = 3 * cfg.stage_angle_rad
    d.set_position(target)
    u = run(d, 0.0, 4.99)
    assert d.state == 'running' and np.max(np.abs(u[-1])) == cfg.drive.amplitude_v
    d.set_position(target)                             # the same command again: no restart
    run(d, 5.0, 6.0)
    assert d.state == 'stalled' and d.stalled
    assert d.target_rad == 0.0                         # holding where it stalled
    assert d.stalled_target_rad == target              # what it could not reach (the
    #                                                    error line says it, not the hold)
    push = run(d, 6.0, 7.0)[:, dr.push_groups(cfg) == d._closed.stage % 2]
    assert np.max(np.abs(push)) < 1e-9                 # no push: the rotor is at the hold
    for _ in range(3):
        d.set_position(target)                         # repeats do not end the stall
        d.voltages(7.0, 0.0)
    assert d.stalled
    d.set_position(target + 0.1)                       # a new command: it tries again
    assert d.stalled_target_rad is None
    assert np.max(np.abs(d.voltages(7.1, 0.0))) == cfg.drive.amplitude_v
    assert d.state == 'running' and d.target_rad == target + 0.1
    run(d, 7.11, 12.2)
    assert d.stalled
    d.clear_stall()                                    # (driver_node: ~/enable true)
    assert np.max(np.abs(d.voltages(12.3, 0.0))) == cfg.drive.amplitude_v


def test_the_stall_watch_runs_only_while_the_drive_pushes(cfg):
    d = dr.MotorDrive(cfg, settings(cfg, mode='closed_loop', command='position',
                                    stall_timeout_s=5.0, encoder_timeout_s=0.5))
    d.encoder = (0.0, 0.0)
    d.set_position(3 * cfg.stage_angle_rad)
    run(d, 0.0, 1.0)
    run(d, 1.0, 12.0, age=1.0)                         # the encoder lost for 11 s: 0 V
    assert d.state == 'encoder timed out'
    run(d, 12.0, 16.9)                                 # back, the rotor where it was
    assert d.state == 'running' and not d.stalled      # pushing again: a new watch
    run(d, 16.9, 17.1)
    assert d.stalled                                   # 5 s of pushing without progress


def test_closed_loop_saturation_is_reported(cfg):
    strong = replace(cfg.drive.closed_loop, kp_v_per_rad=1000.0)
    d = dr.MotorDrive(cfg, settings(cfg, mode='closed_loop', command='position',
                                    gains=strong))
    d.encoder = (0.0, 0.0)
    d.set_position(0.5 * cfg.stage_angle_rad)             # in the first stage: the servo
    u = d.voltages(0.0, 0.0)
    assert d.saturated and np.max(np.abs(u)) == cfg.drive.max_voltage_v


def _motor_with_drive(tmp_path, **drive):
    return motor_yaml(tmp_path / 'motor.yaml', lambda data: data['drive'].update(drive))


def test_the_motor_yaml_is_the_one_source_of_the_drive(tmp_path):
    p = _motor_with_drive(tmp_path, amplitude_v=0.8, period_s=10.0)
    c = load_motor_config(p)
    d = dr.MotorDrive(c, settings(c))
    d.voltages(0.0)
    t = 1.3
    assert d.voltages(t)[0] == pytest.approx(0.8 * math.sin(2 * math.pi * t / 10.0))


@pytest.mark.parametrize('drive, words', [
    ({'amplitude_v': 3.0}, 'amplitude_v (3.0 V) must be <= max_voltage_v'),
    ({'phase_offsets_rad': [0.0, 1.0]}, 'phase_offsets_rad: expected a list of 4'),
    ({'phase_offsets_rad': [0.0, 9.0, 0.0, 0.0]}, 'phase_offsets_rad[1]'),
    ({'phase_offsets_deg': [0.0, 180.0, 180.0, 0.0]}, 'phase_offsets_deg'),
    ({'period_s': 0.01}, 'period_s'),
    ({'closed_loop': {'kp_v_per_rad': 1.0}}, 'closed_loop: missing key'),
])
def test_bad_drive_sections_are_refused_by_name(tmp_path, drive, words):
    with pytest.raises(ConfigError) as exc:
        load_motor_config(_motor_with_drive(tmp_path, **drive))
    assert words in str(exc.value)


def test_phase_clock_velocity_and_position():
    pc = dr.OpenLoopPhase(period_s=12.5, stage_angle_rad=math.pi / 2)
    pc.advance(0.0)
    assert pc.advance(6.25) == pytest.approx(6.25)
    assert pc.open_loop_angle() == pytest.approx(math.pi / 2)
    ts = pc.set_speed(math.pi / 6.25, min_period_s=1.0)     # twice the paper's speed
    assert ts == pytest.approx(6.25)
    pc.advance(6.25 + 3.125)
    assert pc.open_loop_angle() == pytest.approx(math.pi)
    assert pc.set_speed(100.0, min_period_s=2.0) == 2.0       # limited by min_period
    pc.set_position(3 * math.pi / 2 + 0.1, min_period_s=1.0, period_s=12.5)
    pc.advance(100.0)
    assert pc.open_loop_angle() == pytest.approx(3 * math.pi / 2)   # stops on the stage
    pc.set_speed(0.0, 1.0)
    pc.advance(200.0)
    assert pc.open_loop_angle() == pytest.approx(3 * math.pi / 2)


def test_the_open_loop_phase_aligns_to_a_stage_boundary(cfg):
    stage = cfg.stage_angle_rad
    ph = dr.OpenLoopPhase(12.5, stage)
    ph.advance(0.0)
    ph.advance(30.0)                       # the open loop ran 30 s, then stood still
    ph.align(2.6 * stage)                  # the rotor went on to 2.6 stages
    assert ph.t_eff == 2 * 6.25            # the boundary of the stage it is in
    assert ph.advance(100.0) == 2 * 6.25   # the clock restarts there: no jump
    assert ph.advance(101.0) == pytest.approx(2 * 6.25 + 1.0)
    ph.align(2.97 * stage)                 # just short of a boundary: that boundary
    assert ph.t_eff == 3 * 6.25
    ph.align(2.6 * stage, direction=-1)    # the reversed order: one stage ahead
    assert ph.t_eff == 3 * 6.25


def progress_after_switch(cfg, t_closed, t_open, seconds=40.0, direction=1):
    """Open loop, closed loop from ``t_closed``, open loop again from ``t_open``.

    Return the rotation in the ``seconds`` after the switch back and the longest rest.
    """
    from ipmc_motor_ros.model.motor import MotorSimulator
    sim = MotorSimulator(cfg)
    s = settings(cfg, encoder_timeout_s=0.0, direction=direction)
    d = dr.MotorDrive(cfg, s)
    enc = dr.Encoder(4096, velocity_filter_s=0.05)
    angles = []
    for i in range(int(round((t_open + seconds) / 0.01))):
        t = 0.01 * i
        d.encoder = enc.read(sim.state.rotor_angle_rad, sim.time_s)
        if i == round(t_closed / 0.01):
            d.configure(replace(s, mode='closed_loop'))
        if i == round(t_open / 0.01):
            d.configure(replace(s, mode='open_loop'))
        sim.advance(cfg.time_step_s, 10, d.voltages(t, 0.0))
        if t >= t_open:
            angles.append(sim.state.rotor_angle_rad)
    a = np.array(angles)
    rest, longest, ref = 0, 0, a[0]
    for x in a:
        if abs(x - ref) < math.radians(1.0):
            rest += 1
        else:
            ref, longest, rest = x, max(longest, rest), 0
    return a[-1] - a[0], 0.01 * max(longest, rest)


@pytest.mark.parametrize('direction', [1, -1])
@pytest.mark.parametrize('t_closed, t_open', [(8.0, 23.0), (3.0, 30.0)])
def test_back_from_the_closed_loop_the_open_loop_steps_on(cfg, t_closed, t_open, direction):
    # without the alignment these two switches made 430 and 387 deg in 40 s, one resting
    # 8.9 s: the waveform went on from where the open loop had left it. Aligned, every
    # switch measured made 510-568 deg (the open loop's own pace: 6.4 stages, 576 deg)
    # and rested at most 3.7 s, as the open loop does between its stages. In the reversed
    # phase order (the rotor still turns forward, one stage lost) the waveform is one stage
    # ahead: aligned as the forward order, these switches rested 8.1 and 7.9 s and made
    # 461 and 480 deg; aligned one stage ahead, 508-570 deg and at most 3.7 s (six tried)
    turned, rest = progress_after_switch(cfg, t_closed, t_open, direction=direction)
    assert math.degrees(turned) > 0.85 * 576.0, math.degrees(turned)
    assert rest < 4.5, rest
