"""Stepper-style characterisation of the motor: speed against Ts, pull-out torque (ROS-free)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .drive import OpenLoopDrive
from .errors import ConfigError, SimulationError, excerpt
from .motor import PENETRATION_LIMIT_M, MotorSimulator

STEP_TOLERANCE_RAD = math.radians(5.0)


def run_open_loop(sim: MotorSimulator, period_s: float, periods: int = 3,
                  load_torque_nm: float = 0.0, amplitude_v: float | None = None
                  ) -> dict[str, np.ndarray]:
    """Reset ``sim`` and run the paper's open-loop drive for ``periods`` periods."""
    sim.reset()
    sim.load_torque_nm = load_torque_nm
    over = {'period_s': period_s}
    if amplitude_v is not None:
        over['amplitude_v'] = amplitude_v
    drive = OpenLoopDrive.from_config(sim.config, **over)
    dt = sim.config.time_step_s
    n = int(round(periods * period_s / dt))
    trace = sim.run(drive.series(n, dt), dt)
    check_contact(sim, f'Ts = {period_s:g} s, load {load_torque_nm:g} N m')
    return trace


def check_contact(sim: MotorSimulator, what: str) -> None:
    """Refuse a run in which solids interpenetrated or the contact solve failed.

    Such a run is no data point: :class:`SimulationError` names it.
    """
    stats = sim.contact_stats
    if sim.deepest_penetration_m >= PENETRATION_LIMIT_M or stats['solver_failures'] \
            or stats['region_exits']:
        raise SimulationError(
            f'{sim.config.name}, {what}: the contact went wrong (deepest penetration '
            f'{sim.deepest_penetration_m * 1e6:.2f} um, {stats["solver_failures"]} failed '
            f'solves, {stats["region_exits"]} region exits); this run is no data point')


def stage_increments_rad(trace: dict[str, np.ndarray], period_s: float,
                         dt_s: float) -> np.ndarray:
    """Return the rotor advance of each stage (half period) of an open-loop run."""
    per = int(round(0.5 * period_s / dt_s))
    if per < 1:
        raise ConfigError(f'period_s = {excerpt(period_s)} is shorter than two steps '
                          f'of {excerpt(dt_s)} s')
    ends = trace['rotor_angle_rad'][per - 1::per]
    return np.diff(np.concatenate([[0.0], ends]))


def makes_full_steps(sim: MotorSimulator, period_s: float, load_torque_nm: float = 0.0,
                     periods: int = 3) -> bool:
    """Whether every stage after the first advances one stage angle (+-5 deg)."""
    tr = run_open_loop(sim, period_s, periods, load_torque_nm)
    inc = stage_increments_rad(tr, period_s, sim.config.time_step_s)
    return bool(np.all(np.abs(inc[1:] - sim.config.stage_angle_rad) < STEP_TOLERANCE_RAD))


@dataclass(frozen=True)
class SpeedPoint:
    """Mean speed of an open-loop run at one stage time."""

    period_s: float
    step_rate_hz: float          # stages per second = 2 / Ts
    mean_speed_radps: float
    full_steps: bool


def speed_sweep(sim: MotorSimulator, periods_s: Sequence[float],
                n_periods: int = 3) -> list[SpeedPoint]:
    """Mean rotor speed (after the first stage) against Ts."""
    out = []
    for ts in periods_s:
        tr = run_open_loop(sim, ts, n_periods)
        inc = stage_increments_rad(tr, ts, sim.config.time_step_s)
        full = bool(np.all(np.abs(inc[1:] - sim.config.stage_angle_rad) < STEP_TOLERANCE_RAD))
        speed = float(np.sum(inc[1:]) / (0.5 * ts * (inc.size - 1)))
        out.append(SpeedPoint(ts, 2.0 / ts, speed, full))
    return out


def max_step_rate_hz(sim: MotorSimulator, lo_s: float, hi_s: float, iterations: int = 6,
                     load_torque_nm: float = 0.0) -> float:
    """Bisect the shortest Ts (in [lo_s, hi_s]) with full steps; return 2/Ts (stages/s).

    ``hi_s`` must make full steps; returns 0 if it does not.
    """
    if not makes_full_steps(sim, hi_s, load_torque_nm):
        return 0.0
    if makes_full_steps(sim, lo_s, load_torque_nm):
        return 2.0 / lo_s
    for _ in range(iterations):
        mid = 0.5 * (lo_s + hi_s)
        if makes_full_steps(sim, mid, load_torque_nm):
            hi_s = mid
        else:
            lo_s = mid
    return 2.0 / hi_s


def pull_out_torque_nm(sim: MotorSimulator, period_s: float, high_nm: float = 1e-6,
                       iterations: int = 12) -> float:
    """Largest load torque (bisection in [0, high_nm]) at which no step is lost at Ts.

    Returns the lower end of the final bracket, ``high_nm / 2**iterations`` wide (2.4e-10
    N m by default).
    """
    if not makes_full_steps(sim, period_s, 0.0):
        return 0.0
    lo, hi = 0.0, high_nm
    if makes_full_steps(sim, period_s, hi):
        return hi
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if makes_full_steps(sim, period_s, mid):
            lo = mid
        else:
            hi = mid
    return lo
