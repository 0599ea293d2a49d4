"""Closed loop against the strongest open-loop drives: load, speed and missed steps.

Prints, for paper_stepping at U = 1.0 V and Ts = 12.5 s (50 s, 8 stages expected):
* stages made under a load torque by the open-loop sine of eq (7), the open-loop square
  wave of the same phases, the square wave at its best fixed phase between the two strip
  pairs (the second pair's phase pi + delta, delta searched per load over the whole circle in
  15 deg steps), and the encoder closed loop (position target 8 stages ahead);
* the closed loop at 4e-7 N m against its handoff overlap; in position mode, how far it
  passes a target on a stage boundary;
* top speed without lost steps: the open-loop drives at the shortest stage time that still
  makes full stages, the closed loop's speed in velocity mode against the command (up to
  1 rad/s), and its backward travel;
* the deepest penetration over all runs (every run checked as it ends; one that
  penetrates 1 um stops the script).

Usage: python benchmarks/bench_closed_loop.py [--quick]
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model import motor as mm

T_END = 50.0
STAGES = 8
#: The deepest penetration over every run of this script (each run is checked as it ends:
#: a reset clears the simulator's own record).
DEEPEST = [0.0]


def checked(sim):
    """Record the run's deepest penetration; a run that penetrates is no data point."""
    DEEPEST[0] = max(DEEPEST[0], sim.deepest_penetration_m)
    if sim.deepest_penetration_m >= mm.PENETRATION_LIMIT_M:
        raise SystemExit(f'a run penetrated {sim.deepest_penetration_m * 1e6:.2f} um: '
                         'the contact went wrong, no figure from it')


def open_loop(sim, load, shape='sine', delta_deg=0.0, period_s=None, t_end=T_END):
    """Stages made by an open-loop drive; ``delta_deg`` shifts the second pair's phase."""
    cfg = sim.config
    sim.reset()
    sim.load_torque_nm = load
    dt = cfg.time_step_s
    n = int(t_end / dt)
    t = (np.arange(n) + 0.5) * dt
    wt = 2 * np.pi * t / (period_s or cfg.drive.period_s)
    phases = np.array(cfg.drive.phase_offsets_rad)
    phases = np.where(np.cos(phases) < 0.0, phases + math.radians(delta_deg), phases)
    wave = np.sin(wt[:, None] + phases[None, :])
    if shape == 'square':
        wave = np.sign(wave)
    tr = sim.run(cfg.drive.amplitude_v * wave)
    checked(sim)
    return tr['rotor_angle_rad'][-1] / cfg.stage_angle_rad


def full_stages(sim, shape, delta_deg, period_s):
    """Whether 4 periods make their 8 stages (at most half a stage short)."""
    return open_loop(sim, 0.0, shape, delta_deg, period_s, 4 * period_s) >= 7.5


def closed_loop(sim, load, target_rad=None, speed=None, t_end=T_END, overlap_s=None,
                max_speed=None):
    cfg = sim.config
    sim.reset()
    sim.load_torque_nm = load
    over = {k: v for k, v in (('handoff_overlap_s', overlap_s),
                              ('max_speed_radps', max_speed)) if v is not None}
    drive = dr.ClosedLoopDrive.from_config(cfg, 'position' if speed is None else 'velocity',
                                           **over)
    if speed is None:
        drive.set_position_target(target_rad)
    else:
        drive.set_velocity_target(speed)
    enc = dr.Encoder(4096, velocity_filter_s=0.05)
    angles = []
    dt = cfg.time_step_s                       # control ticks of 10 physics steps
    for _ in range(int(round(t_end / (10 * dt)))):
        pos, vel = enc.read(sim.state.rotor_angle_rad, sim.time_s)
        angles.append(sim.advance(dt, 10, drive.voltages(sim.time_s, pos, vel)).rotor_angle_rad)
    checked(sim)
    return np.array(angles)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='fewer loads, no phase search')
    args = ap.parse_args()
    cfg = mm.load_motor_config('paper_stepping')
    sim = mm.MotorSimulator(cfg)
    loads = [0.0, 3e-8, 1e-7, 3e-7] if args.quick else \
        [0.0, 1e-8, 3e-8, 5e-8, 1e-7, 2e-7, 3e-7, 4e-7, 5e-7, 1e-6]
    shifts = [0.0] if args.quick else list(range(-165, 181, 15))   # the whole circle
    print(f'# {cfg.name}: U = {cfg.drive.amplitude_v:g} V, Ts = {cfg.drive.period_s:g} s, '
          f'{T_END:g} s, {STAGES} stages expected')
    print(f'{"load [N m]":>11} {"sine":>7} {"square":>7} {"best pair phase":>17} '
          f'{"closed":>7}')
    for load in loads:
        sine = open_loop(sim, load, 'sine')
        square = open_loop(sim, load, 'square')
        best = max(((open_loop(sim, load, 'square', s), s) for s in shifts),
                   key=lambda x: x[0])
        if load == 0.0:
            best_at_zero = best[1]
        closed = closed_loop(sim, load, STAGES * cfg.stage_angle_rad)[-1] / cfg.stage_angle_rad
        print(f'{load:11.1e} {sine:7.2f} {square:7.2f} {best[0]:8.2f} ({best[1]:+4.0f} deg)  '
              f'{closed:7.2f}')
    best_phase = {}
    if not args.quick:
        print('closed loop at 4e-7 N m against its handoff overlap (stages made):')
        for overlap in (0.5, 1.0, 2.0, 3.0):
            a = closed_loop(sim, 4e-7, STAGES * cfg.stage_angle_rad, overlap_s=overlap)
            print(f'  overlap {overlap:3.1f} s: {a[-1] / cfg.stage_angle_rad:5.2f}')
        best_phase = {'sine': 0.0, 'square': 0.0, 'square, best pair phase': best_at_zero}
    print('top speed without lost steps, no load (open loop: 180 deg per period at the '
          'shortest Ts of 12.5, 11, 10, 9, 8, 7.5, 7, 6.5, 6, 5.5, 5 s that makes its 8 stages in '
          '4 periods):')
    for name, delta in (best_phase or {'sine': 0.0}).items():
        shape = 'sine' if name == 'sine' else 'square'
        top = None
        for ts in (12.5, 11.0, 10.0, 9.0, 8.0, 7.5, 7.0, 6.5, 6.0, 5.5, 5.0):
            if not full_stages(sim, shape, delta, ts):
                break
            top = ts
        label = f'{name} ({delta:+.0f} deg)' if name.endswith('phase') else name
        print(f'  open loop, {label:32s} ' + (f'Ts {top:4.1f} s: {np.pi / top:.3f} rad/s'
                                                if top else 'none at 12.5 s'))
    print(f'{"closed loop, speed cmd [rad/s]":>31} {"achieved":>9} {"backward [deg]":>15}')
    for speed in (0.1, 0.2, 0.3, 0.5, 0.7, 1.0):
        a = closed_loop(sim, 0.0, speed=speed, t_end=40.0, max_speed=2.0)
        achieved = (a[-1] - a[1000]) / 30.0
        back = float(np.max(np.maximum.accumulate(a) - a))
        print(f'{speed:31.2f} {achieved:9.3f} {math.degrees(back):15.2f}')
    print('position mode, a target on a stage boundary (the rotor passes it by):')
    for stages in (1, 2, 4):
        target = stages * cfg.stage_angle_rad
        a = closed_loop(sim, 0.0, target, t_end=stages * 0.5 * cfg.drive.period_s + 10.0)
        print(f'  target {math.degrees(target):5.0f} deg: passed by at most '
              f'{math.degrees(max(0.0, a.max() - target)):.2f} deg, ends '
              f'{math.degrees(a[-1] - target):+.2f} deg from it')
    print(f'deepest penetration over all runs: {DEEPEST[0] * 1e6:.3f} um')


if __name__ == '__main__':
    main()
