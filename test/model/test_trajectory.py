"""Trajectories for rotor_joint: the reference curve, what is refused, the closed loop on it."""

import math

import numpy as np
import pytest

from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.model.trajectory import TrackingStats, TrajectoryError, check


def test_hermite_points_reproduce_a_cubic_exactly():
    # a cubic Hermite interpolant is exact on a cubic: p(t) = t^3 / 30 + t / 10
    ts = [1.0, 2.5, 4.0]
    p = lambda t: t ** 3 / 30 + t / 10            # noqa: E731
    v = lambda t: t ** 2 / 10 + 0.1               # noqa: E731
    traj = check(ts, [p(t) for t in ts], [v(t) for t in ts], start_rad=p(0.0),
                 max_speed_radps=2.0)    # (from the start at rest: a cubic of its own)
    for t in np.linspace(1.0, 3.99, 37):
        pos, vel = traj.sample(t)
        assert pos == pytest.approx(p(t), abs=1e-12) and vel == pytest.approx(v(t), abs=1e-12)
    assert traj.sample(5.0) == (p(4.0), 0.0)                    # the last point held


def test_without_velocities_the_reference_is_straight_lines_from_the_start():
    traj = check([2.0, 4.0], [1.0, 1.5], None, start_rad=0.5, max_speed_radps=1.0)
    assert traj.sample(1.0) == pytest.approx((0.75, 0.25))      # from where the rotor was
    assert traj.sample(3.0) == pytest.approx((1.25, 0.25))
    assert traj.duration_s == 4.0


@pytest.mark.parametrize('times,pos,vel,match', [
    ([], [], None, 'no points'),
    ([1.0, 1.0], [0.1, 0.2], None, r'point 1: time_from_start 1 s is not after 1 s'),
    ([1.0, 2.0], [0.2, 0.1], None, 'point 1: position 0.1 rad is behind 0.2 rad'),
    ([1.0], [0.1], [-0.1], 'point 0: velocity -0.1 rad/s is negative'),
    ([1.0], [0.9], None, r"point 0: 0.9 rad/s is faster than the drive's max_speed 0.5"),
    ([1.0], [float('nan')], None, 'point 0: not a finite number'),
    ([1.0, 2.0], [0.1], None, '1 positions for 2 points'),
    ([1.0, 2.0], [0.1, 0.2], [0.0], '1 velocities for 2 points'),
    ([1.0], [-0.1], None, 'behind 0 rad'),
    ([0.0, 1.0], [0.05, 0.3], None, r'point 0: at 0 s it is at 0.05 rad, the rotor at 0 rad'),
    ([0.0], [0.0], None, 'only a point at 0 s'),
    ([0.0, 1.0, 1.0], [0.0, 0.1, 0.2], None, 'point 2: time_from_start 1 s is not after'),
    # the Hermite curve between legal points: backwards, or past max_speed in the middle
    ([1.0, 2.0], [0.25, 0.3], [0.5, 0.5], 'point 1: the curve to it runs backwards'),
    ([1.0], [0.5], [0.0], r'point 0: the curve to it reaches 0.75 rad/s, faster'),
])
def test_what_the_motor_cannot_follow_is_refused_naming_the_point(times, pos, vel, match):
    with pytest.raises(TrajectoryError, match=match):
        check(times, pos, vel, start_rad=0.0, max_speed_radps=0.5)


def test_a_start_point_at_time_zero_and_the_encoders_quantisation_are_taken():
    # what joint_trajectory_controller and MoveIt send: point 0 at 0 s where the rotor
    # is, as read from joint_states; the encoder reads it up to a count (1.5e-3 rad) off
    from ipmc_motor_ros.model.trajectory import START_TOLERANCE_RAD
    encoder = -0.679553                       # the true angle -0.68, quantised
    traj = check([0.0, 5.0], [-0.68, -0.68 + 1.0], None, start_rad=encoder,
                 max_speed_radps=0.5)
    assert traj.start_rad == -0.68 and traj.times_s == (5.0,)
    assert traj.sample(0.0) == (-0.68, 0.0) and traj.sample(2.5) == (
        pytest.approx(-0.18), pytest.approx(0.2))
    # without the point at 0 s, a first point a hair behind the reading is taken too
    traj = check([5.0], [encoder - 0.5 * START_TOLERANCE_RAD], None, start_rad=encoder,
                 max_speed_radps=0.5)
    assert traj.positions_rad[0] < encoder
    with pytest.raises(TrajectoryError, match='point 0: position'):
        check([5.0], [encoder - 2 * START_TOLERANCE_RAD], None, start_rad=encoder,
              max_speed_radps=0.5)


def test_tracking_stats():
    s = TrackingStats()
    for e in (0.1, -0.3, 0.2):
        s.add(e)
    assert s.max_abs_rad == 0.3 and s.last_rad == 0.2
    assert s.rms_rad == pytest.approx(math.sqrt((0.01 + 0.09 + 0.04) / 3))


def closed_loop(cfg, start, each=None):
    """Run the closed loop on the simulator for 30 s; ``start(drive, a0)`` at t = 0.01 s.

    ``each(drive, ref, t)``, if given, runs every control tick after that.
    """
    sim = MotorSimulator(cfg)
    d = dr.MotorDrive(cfg, dr.DriveSettings.from_config(
        cfg, mode='closed_loop', command='position', direction=1, ramp_s=0.0,
        encoder_timeout_s=0.0))
    enc = dr.Encoder(4096, velocity_filter_s=0.05)
    a0 = sim.state.rotor_angle_rad
    ref = check([10.0, 20.0], [a0 + math.pi / 2, a0 + math.pi], [0.0, 0.0], start_rad=a0,
                max_speed_radps=cfg.drive.max_speed_radps)
    err = []
    for i in range(3000):                               # 100 Hz control, 10 substeps
        t = 0.01 * i
        d.encoder = enc.read(sim.state.rotor_angle_rad, sim.time_s)
        if i == 1:
            start(d, ref, t)
        elif i > 1 and each is not None:
            each(d, ref, t)
        sim.advance(cfg.time_step_s, 10, d.voltages(t, 0.0))
        err.append(ref.sample(t)[0] - sim.state.rotor_angle_rad)
    return np.array(err), d, sim, ref


def test_the_closed_loop_follows_a_two_stage_trajectory_better_than_a_step():
    cfg = load_motor_config('paper_stepping')
    # two stages (180 deg) in 20 s, resting at each; against the strongest plain command:
    # the closed loop sent the final position at once
    err, d, sim, ref = closed_loop(cfg, lambda d, ref, t: d.follow(ref, t))
    step, *_ = closed_loop(cfg, lambda d, ref, t: d.set_position(ref.positions_rad[-1]))
    rms = math.sqrt(np.mean(err ** 2))
    assert rms < 0.5 * math.sqrt(np.mean(step ** 2))
    assert math.degrees(rms) < 15.0 and math.degrees(np.max(np.abs(err))) < 25.0
    assert abs(math.degrees(err[-1])) < 5.0                    # it holds the last point
    assert d.trajectory is None and d.position_command == ref.positions_rad[-1]
    # the drive's own account of the error (reference - encoder) agrees
    assert d.tracking.rms_rad == pytest.approx(rms, rel=0.2)
    assert sim.deepest_penetration_m < 1e-6


def test_following_the_trajectory_beats_streaming_its_samples_as_commands():
    # what joint_trajectory_controller behind the bridge sends: the interpolated position,
    # a new position command every control cycle. The drive's own follow() (the whole
    # trajectory, its speed as feed-forward) against that stream, on the same trajectory
    cfg = load_motor_config('paper_stepping')
    err, *_ = closed_loop(cfg, lambda d, ref, t: d.follow(ref, t))
    stream, *_ = closed_loop(cfg, lambda d, ref, t: d.set_position(ref.sample(t)[0]),
                             each=lambda d, ref, t: d.set_position(ref.sample(t)[0]))
    rms, rms_stream = (math.degrees(math.sqrt(np.mean(e ** 2))) for e in (err, stream))
    assert rms < 0.7 * rms_stream, (rms, rms_stream)
    # the figures the README quotes (about 10 and 22 deg RMS)
    assert 5.0 < rms < 15.0 and 15.0 < rms_stream < 30.0, (rms, rms_stream)


def test_a_trajectory_needs_the_closed_loop_on_position():
    cfg = load_motor_config('paper_stepping')
    d = dr.MotorDrive(cfg, dr.DriveSettings.from_config(
        cfg, mode='open_loop', command='position', direction=1, ramp_s=0.0,
        encoder_timeout_s=0.0))
    traj = check([1.0], [0.1], None, start_rad=0.0, max_speed_radps=0.5)
    with pytest.raises(TrajectoryError, match='needs mode closed_loop and command position'):
        d.follow(traj, 0.0)
