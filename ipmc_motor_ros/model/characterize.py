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
#: Steady stepping is judged on the stages after these (the start's transient).
SETTLE_STAGES = 2
#: Periods a steady-stepping judgement runs: 12 stages, 10 of them judged.
STEADY_PERIODS = 6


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


def steps_steadily(sim: MotorSimulator, period_s: float, load_torque_nm: float = 0.0,
                   periods: int = STEADY_PERIODS, settle_stages: int = SETTLE_STAGES) -> bool:
    """Whether every stage after the first ``settle_stages`` advances one stage angle.

    The judgement of the limits and windows: the first stages depend on where the rotor
    starts against the drive's phase (a start far from the handoff position loses them
    and then steps), the stages after them on the motor alone.
    """
    tr = run_open_loop(sim, period_s, periods, load_torque_nm)
    inc = stage_increments_rad(tr, period_s, sim.config.time_step_s)
    return bool(np.all(np.abs(inc[settle_stages:] - sim.config.stage_angle_rad)
                       < STEP_TOLERANCE_RAD))


@dataclass(frozen=True)
class StepRateLimit:
    """The shortest stage time with steady steps, found by a scan down from ``from_s``."""

    period_s: float              # the shortest Ts of the scan at and above which all step
    resolution_s: float          # the scan's finest spacing: the next shorter Ts tried loses
    also_full_s: tuple[float, ...]   # shorter Ts tried that step again (none: monotone)

    @property
    def step_rate_hz(self) -> float:
        """Stages per second at the limit (2 / Ts)."""
        return 2.0 / self.period_s


def step_rate_limit(sim: MotorSimulator, from_s: float, down_to_s: float,
                    spacings_s: Sequence[float] = (0.5, 0.05, 0.01),
                    load_torque_nm: float = 0.0) -> StepRateLimit:
    """Scan Ts down from ``from_s`` (which must step) in each spacing in turn.

    Each finer scan starts at the last Ts that stepped in the coarser one and stops at the
    first that loses steps; the coarse scan goes on to ``down_to_s`` so that Ts shorter than
    the first loss which step again are found and reported instead of hidden (a bisection
    assumes the answer is monotone in Ts and would land anywhere in such a region).
    """
    def ok(ts: float) -> bool:
        return steps_steadily(sim, ts, load_torque_nm)

    if not ok(from_s):
        raise SimulationError(f'{sim.config.name}: Ts = {from_s:g} s does not step; no '
                              'step-rate limit below it')
    limit, also = from_s, []
    coarse = spacings_s[0]
    ts, lost = from_s, False
    for k in range(1, int(math.floor((from_s - down_to_s) / coarse + 1e-9)) + 1):
        ts = round(from_s - k * coarse, 9)
        if ok(ts):
            if lost:
                also.append(ts)
            else:
                limit = ts
        else:
            lost = True
    for coarser, spacing in zip(spacings_s, spacings_s[1:]):
        for _ in range(int(round(coarser / spacing)) - 1):
            ts = round(limit - spacing, 9)
            if ts < down_to_s or not ok(ts):
                break
            limit = ts
    return StepRateLimit(limit, spacings_s[-1], tuple(also))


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


def pull_out_torque_nm(sim: MotorSimulator, period_s: float, high_nm: float = 1e-6,
                       iterations: int = 12) -> float:
    """Largest load torque (bisection in [0, high_nm]) that still steps steadily at Ts.

    Returns the lower end of the final bracket, ``high_nm / 2**iterations`` wide (2.4e-10
    N m by default).
    """
    if not steps_steadily(sim, period_s, 0.0):
        return 0.0
    lo, hi = 0.0, high_nm
    if steps_steadily(sim, period_s, hi):
        return hi
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if steps_steadily(sim, period_s, mid):
            lo = mid
        else:
            hi = mid
    return lo
