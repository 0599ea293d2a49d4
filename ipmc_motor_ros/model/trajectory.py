"""A joint trajectory for the rotor, and how closely the drive follows it (no ROS).

A :class:`Trajectory` is what ``trajectory_msgs/JointTrajectory`` carries for
``rotor_joint``: points of position (rad), optionally velocity (rad/s), at times from its
start (s). :meth:`Trajectory.sample` gives the reference at any time: a cubic Hermite
curve between points with velocities, straight lines without; before the first point a
line from where the rotor was when the trajectory was taken; after the last, that point
held. A point at time 0 is the start state: within ``START_TOLERANCE_RAD`` of the rotor,
where the reference starts. :func:`check` refuses what the motor cannot do
(:class:`TrajectoryError`, naming the point): the strips push the teeth one way like
pawls, so positions never decrease (the first within ``START_TOLERANCE_RAD`` of the rotor)
and velocities are never negative; no segment is faster than the drive's top speed, and
with velocities the cubic between two points (sampled at 63 inner points) neither runs
backwards nor exceeds that speed.
:class:`TrackingStats` sums up the error between the reference and the encoder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .errors import ModelError

#: How far behind the rotor's reading a trajectory may start (rad): the encoder's
#: quantisation and noise (a 4096-count encoder reads within 1.5e-3 rad) must not make a
#: trajectory from "where the rotor is" look like one that runs backwards.
START_TOLERANCE_RAD = 0.01


class TrajectoryError(ModelError):
    """A trajectory the motor cannot follow (the message names the point and why)."""


@dataclass(frozen=True)
class Trajectory:
    """Reference positions of the rotor in time, from ``start_rad`` at t = 0."""

    times_s: tuple[float, ...]          # from the start, strictly increasing, > 0 first
    positions_rad: tuple[float, ...]
    velocities_radps: tuple[float, ...] | None
    start_rad: float

    @property
    def duration_s(self) -> float:
        """Return the time of the last point."""
        return self.times_s[-1]

    def sample(self, t_s: float) -> tuple[float, float]:
        """Return the reference (position rad, velocity rad/s) at ``t_s`` from the start.

        Before the start (``t_s`` <= 0) the start, held; after the last point that point, held.
        """
        ts, ps = self.times_s, self.positions_rad
        vs = self.velocities_radps
        if t_s >= ts[-1]:
            return ps[-1], 0.0
        if t_s <= 0.0:                  # not started yet (a stamp ahead): hold the start
            return self.start_rad, 0.0
        t0, p0, v0 = 0.0, self.start_rad, 0.0
        for i, t1 in enumerate(ts):
            if t_s < t1:
                p1 = ps[i]
                v1 = vs[i] if vs is not None else 0.0
                break
            t0, p0 = t1, ps[i]
            v0 = vs[i] if vs is not None else 0.0
        h = t1 - t0
        s = min(max((t_s - t0) / h, 0.0), 1.0)
        if vs is None:
            return p0 + (p1 - p0) * s, (p1 - p0) / h
        # cubic Hermite on [t0, t1] with end slopes v0, v1
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        pos = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1
        d00, d10 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1
        d01, d11 = -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        vel = (d00 * p0 + d01 * p1) / h + d10 * v0 + d11 * v1
        return pos, vel


def check(times_s: Sequence[float], positions_rad: Sequence[float],
          velocities_radps: Sequence[float] | None, *, start_rad: float,
          max_speed_radps: float) -> Trajectory:
    """Return the trajectory, or raise :class:`TrajectoryError` naming what is wrong."""
    ts = [float(t) for t in times_s]
    ps = [float(p) for p in positions_rad]
    if not ts:
        raise TrajectoryError('no points')
    if len(ps) != len(ts):
        raise TrajectoryError(f'{len(ps)} positions for {len(ts)} points')
    vs = None
    if velocities_radps is not None and len(velocities_radps):
        vs = [float(v) for v in velocities_radps]
        if len(vs) != len(ts):
            raise TrajectoryError(f'{len(vs)} velocities for {len(ts)} points (give one '
                                  'a point, or none)')
    start = float(start_rad)
    k0 = 0                   # the message's point numbers are the message's
    if ts and ts[0] == 0.0:
        # a point at time 0 is the start state (joint_trajectory_controller and MoveIt send
        # one): where the rotor must be, within the tolerance; the reference starts there
        if not abs(ps[0] - start) <= START_TOLERANCE_RAD:
            raise TrajectoryError(f'point 0: at 0 s it is at {ps[0]:g} rad, the rotor at '
                                  f'{start:g} rad (more than {START_TOLERANCE_RAD:g} rad '
                                  'apart: a trajectory starts where the rotor is)')
        start, k0 = ps[0], 1
        ts, ps = ts[1:], ps[1:]
        if vs is not None:
            vs = vs[1:]
        if not ts:
            raise TrajectoryError('only a point at 0 s: nowhere to go')
    prev_t, prev_p = 0.0, start
    for i, (t, p) in enumerate(zip(ts, ps)):
        v = vs[i] if vs is not None else 0.0
        if not (math.isfinite(t) and math.isfinite(p) and math.isfinite(v)):
            raise TrajectoryError(f'point {i + k0}: not a finite number')
        if t <= prev_t:
            raise TrajectoryError(f'point {i + k0}: time_from_start {t:g} s is not after '
                                  f'{prev_t:g} s')
        if p < prev_p - (START_TOLERANCE_RAD if i == 0 else 1e-12):
            raise TrajectoryError(f'point {i + k0}: position {p:g} rad is behind {prev_p:g} rad '
                                  '(the motor turns one way: its strips push the teeth '
                                  'like pawls)')
        if v < 0.0:
            raise TrajectoryError(f'point {i + k0}: velocity {v:g} rad/s is negative (the motor '
                                  'turns one way)')
        speed = (p - prev_p) / (t - prev_t)
        if speed > max_speed_radps * (1 + 1e-9) or v > max_speed_radps * (1 + 1e-9):
            raise TrajectoryError(f'point {i + k0}: {max(speed, v):.4g} rad/s is faster than the '
                                  f'drive\'s max_speed {max_speed_radps:g} rad/s')
        prev_t, prev_p = t, p
    traj = Trajectory(tuple(ts), tuple(ps), None if vs is None else tuple(vs), start)
    if vs is not None:       # the cubic between the points: never backwards, never too fast
        for i in range(len(ts)):
            t0 = ts[i - 1] if i else 0.0
            speeds = [traj.sample(t0 + (ts[i] - t0) * k / 64)[1] for k in range(1, 64)]
            if min(speeds) < -1e-9:
                raise TrajectoryError(f'point {i + k0}: the curve to it runs backwards '
                                      f'({min(speeds):.4g} rad/s; the motor turns one way: '
                                      'lower the velocities at its ends)')
            if max(speeds) > max_speed_radps * (1 + 1e-9):
                raise TrajectoryError(f'point {i + k0}: the curve to it reaches {max(speeds):.4g} '
                                      f'rad/s, faster than the drive\'s max_speed '
                                      f'{max_speed_radps:g} rad/s')
    return traj


class TrackingStats:
    """Tracking error (reference - encoder) over a trajectory: max, RMS, last."""

    def __init__(self) -> None:
        self.samples = 0
        self.max_abs_rad = 0.0
        self._sum_sq = 0.0
        self.last_rad = 0.0

    def add(self, error_rad: float) -> None:
        """Take one error sample."""
        self.samples += 1
        self.max_abs_rad = max(self.max_abs_rad, abs(error_rad))
        self._sum_sq += error_rad * error_rad
        self.last_rad = error_rad

    @property
    def rms_rad(self) -> float:
        """Return the RMS error (0 before any sample)."""
        return math.sqrt(self._sum_sq / self.samples) if self.samples else 0.0
