"""Whole-motor step cost at 1 kHz, beside the actuator-only step, plus the motor's limits.

Prints, from one run on this machine:
* cost per simulated millisecond of the whole motor (4 actuators, FEM reduced strips,
  contact, rotor): compiled loop (``MotorSimulator.run``), the ROS node's pattern
  (``advance`` of 10 steps per 10 ms tick), and ``step`` called from Python every 1 ms;
  the actuator-only compiled step in the same run; the real-time factor; where the time
  of a step goes (the exact kinematics, the jacobians, the contact search);
* the largest viscous friction at which paper_stepping still makes 90 deg stages, the
  highest step rate (shortest Ts, scanned down to 0.01 s) with them, the pull-out torque
  against the step rate, the windows of tilt, clamp radius and tooth height that make them
  from every start angle tried (the shipped values' margins), the stages against the
  strip-tooth friction coefficient, and paper_literal's stall. Each limit is judged by
  steady stepping (:func:`characterize.steps_steadily`: every stage after the first two
  of twelve), and every run is checked for contact: one that penetrates is an error, not a
  figure.

Usage: python benchmarks/bench_motor.py [--quick | --limits]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model import characterize as ch
from ipmc_motor_ros.model import motor as mm
from ipmc_motor_ros.model.drive import OpenLoopDrive


def timed(fn, repeat=3):
    best = float('inf')
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def friction_threshold(cfg, sim, lo=1e-7, hi=1e-5, iterations=8):
    def ok(b):
        dyn = dataclasses.replace(cfg.rotor_dynamics, viscous_friction_nms=b)
        s = mm.MotorSimulator(dataclasses.replace(cfg, rotor_dynamics=dyn),
                              strip_model=sim.strip_model)
        return ch.steps_steadily(s, cfg.drive.period_s)
    if not ok(lo):
        return 0.0
    for _ in range(iterations):
        mid = (lo * hi) ** 0.5
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='skip the limit searches')
    ap.add_argument('--limits', action='store_true', help='the limit searches alone')
    args = ap.parse_args()
    t0 = time.perf_counter()
    cfg = mm.load_motor_config('paper_stepping')
    sim = mm.MotorSimulator(cfg)
    t_build = time.perf_counter() - t0
    if not args.limits:
        timings(cfg, sim, t_build)
    if args.quick:
        return
    limits(cfg, sim)


def timings(cfg, sim, t_build):
    """Print the step's cost in its three call patterns and where its time goes."""
    dt = cfg.time_step_s
    n = 20000
    u = OpenLoopDrive.from_config(cfg).series(n, dt)
    sim.run(u[:10])
    t_run = timed(lambda: (sim.reset(), sim.run(u)))

    def node_pattern():
        sim.reset()
        for k in range(0, n, 10):
            sim.advance(dt, 10, u[k])
    t_adv = timed(node_pattern)

    def per_step():
        sim.reset()
        for k in range(n):
            sim.step(dt, u[k])
    t_step = timed(per_step, repeat=1)
    asim = act.ActuatorSimulator(cfg.actuator, 4)
    asim.run(u[:10], cfg.time_step_s)
    t_act = timed(lambda: (asim.reset(), asim.run(u, cfg.time_step_s)))
    us = 1e6 / n
    print(f'# paper_stepping, {n} steps of {dt * 1e3:g} ms; simulator built in {t_build:.2f} s '
          f'(strip model from cache: {sim.strip_model.loaded_from_cache})')
    print(f'{"what":<58} {"us per sim ms":>14} {"x real time":>12}')
    for name, t in (('whole motor, compiled loop (MotorSimulator.run)', t_run),
                    ('whole motor, advance(10 steps) per 10 ms (node pattern)', t_adv),
                    ('whole motor, step() from Python every 1 ms', t_step),
                    ('actuators only (4), compiled loop, same run', t_act)):
        print(f'{name:<58} {t * us:14.2f} {n * dt / t:12.0f}')
    for name, t in (('MotorSimulator.run', t_run), ('the node pattern', t_adv)):
        print(f'goal <= 5 us per simulated ms (>= 200x real time), {name}: '
              f'{"met" if t * us <= 5 else "NOT met"} ({t * us:.1f} us)')
    where_the_time_goes(sim, u, t_run * us)


def limits(cfg, sim):
    """Print the motor's limits and windows, each judged by steady stepping."""
    b_max = friction_threshold(cfg, sim)
    print(f'largest viscous friction with 90 deg stages: {b_max:.2e} N m s '
          f'(shipped {cfg.rotor_dynamics.viscous_friction_nms:.1e}, Table 4 8.0e-05)')
    paper_ts = cfg.drive.period_s
    lim = ch.step_rate_limit(sim, paper_ts, 5.0)
    again = ', '.join(f'{t:.2f}' for t in lim.also_full_s) or 'none'
    print(f'highest step rate with steady steps: {lim.step_rate_hz:.3f} stages/s (Ts = '
          f'{lim.period_s:.2f} s; Ts = {lim.period_s - lim.resolution_s:.2f} s loses steps; '
          f'shorter Ts that step again, 0.5 s apart: {again})')
    tq = ch.pull_out_torque_nm(sim, paper_ts)
    print(f'pull-out torque at Ts = {paper_ts:g} s: {tq:.2e} N m')
    speeds = ch.speed_sweep(sim, [paper_ts, 16.0, 25.0])
    for p in speeds:
        print(f'  Ts {p.period_s:5.1f} s: {p.mean_speed_radps:.4f} rad/s, x Ts / pi = '
              f'{p.mean_speed_radps * p.period_s / np.pi:.3f}')
    print('pull-out torque against step rate:')
    for ts in (10.5, paper_ts, 16.0, 25.0):
        print(f'  Ts {ts:5.1f} s ({2 / ts:.3f} stages/s): '
              f'{ch.pull_out_torque_nm(sim, ts):.2e} N m')
    print('geometry windows (steady 90 deg stages at the paper drive, judged after the first '
          f'{ch.SETTLE_STAGES} stages of {2 * ch.STEADY_PERIODS}, from each of the starts '
          f'{", ".join(f"+{o:g}" for o in START_OFFSETS_DEG)} deg off the shipped angle, each '
          'moved to the nearest angle where the straight strips are clear of the teeth):')
    rc0 = cfg.stator.clamp_radius_m
    h0 = cfg.rotor.tooth_height_m
    windows = (
        ('tilt [deg]', np.degrees(cfg.stator.tilt_rad[0]),
         (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 6.5, 6.75, 7.0, 8.0),
         lambda c, x: dataclasses.replace(c, stator=dataclasses.replace(
             c.stator, tilt_rad=(np.radians(x),) * c.n_actuators))),
        ('clamp radius [mm]', rc0 * 1e3,
         tuple(round(rc0 * 1e3 + d, 2) for d in (-1.0, -0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4,
                                                  0.6)),
         lambda c, x: dataclasses.replace(c, stator=dataclasses.replace(
             c.stator, clamp_radius_m=x * 1e-3))),
        ('tooth height [mm]', h0 * 1e3,
         tuple(round(h0 * 1e3 + d, 2) for d in (-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6,
                                                  0.8, 1.0, 1.2)),
         lambda c, x: dataclasses.replace(c, rotor=dataclasses.replace(
             c.rotor, tooth_height_m=x * 1e-3))),
    )
    for label, shipped, values, change in windows:
        good = []
        for x in values:
            verdicts = []
            for off in START_OFFSETS_DEG:
                s = started_clear(shifted(change(cfg, x), off), sim)
                ok = s is not None and ch.steps_steadily(s, cfg.drive.period_s)
                start = '-' if s is None else \
                    f'{np.degrees(s.config.rotor_dynamics.initial_angle_rad):.0f}'
                verdicts.append((ok, f'{start}: {"steps" if ok else "lost"}'))
            every = all(ok for ok, _ in verdicts)
            print(f'  {label} {x:7.2f}: {"steady" if every else "loses steps"} (start deg '
                  + ', '.join(t for _, t in verdicts) + ')')
            if every:
                good.append(x)
        span = f'{min(good):.2f} to {max(good):.2f}' if good else 'none'
        print(f'  -> {label}: steady from every start for {span} of those tried; shipped '
              f'{shipped:.2f}')
    print(f'strip-tooth friction coefficient ({ch.STEADY_PERIODS} periods at the paper drive):')
    for mu in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8):
        c_mu = dataclasses.replace(cfg, contact=mm.ContactParams(friction_coefficient=mu))
        s = mm.MotorSimulator(c_mu, strip_model=sim.strip_model)
        tr = ch.run_open_loop(s, cfg.drive.period_s, periods=ch.STEADY_PERIODS)
        inc = np.degrees(ch.stage_increments_rad(tr, cfg.drive.period_s, cfg.time_step_s))
        ok = bool(np.all(np.abs(np.radians(inc[ch.SETTLE_STAGES:]) - cfg.stage_angle_rad)
                         < ch.STEP_TOLERANCE_RAD))
        print(f'  mu {mu:.1f}: {"steady" if ok else "loses steps"}; stages '
              + ' '.join(f'{x:.0f}' for x in inc) + ' deg')
    lit = mm.MotorSimulator(mm.load_motor_config('paper_literal'))
    tr = ch.run_open_loop(lit, lit.config.drive.period_s, periods=4)
    ang = np.degrees(tr['rotor_angle_rad'])
    print(f'paper_literal over 4 periods: rotor between {ang.min():.2f} and {ang.max():.2f} deg, '
          f'ends at {ang[-1]:.2f} deg; peak contact force {tr["contact_force_n"].max() * 1e3:.2f} '
          f'mN; deepest penetration {lit.deepest_penetration_m * 1e6:.3f} um; projections in '
          f'{lit.contact_stats["projections"] / lit.contact_stats["steps"]:.1%} of its steps')
    print('deepest penetration, paper_stepping (last run): '
          f'{sim.deepest_penetration_m * 1e6:.3f} um, projections '
          f'{sim.contact_stats["projections"]}')


def where_the_time_goes(sim, u, step_us):
    """Print the cost of the step's parts, each in a compiled loop of its own, in this run.

    On the state of the paper drive after 3 s (strips bent, in contact): placing the 4
    strips (the exact kinematics at every piece and station), the jacobian of a strip, the
    contact search (rotor and strip pairs), against the whole step.
    """
    from numba import njit

    from ipmc_motor_ros.model.contact import find_contacts, segment_sagitta
    from ipmc_motor_ros.model.kinematics import place_strip, strip_jacobian

    @njit
    def places(n, shape, q, kap, clamp, e, nn, pos, nu, tau, vals, ang):
        for _ in range(n):
            for k in range(q.shape[0]):
                place_strip(kap[k], q, k, shape, clamp, e, nn, pos, nu, tau, vals, ang)

    @njit
    def jacobians(n, shape, e, nn, ang, jac, ab, need):
        for _ in range(n):
            for k in range(ang.shape[0]):
                strip_jacobian(k, shape, e, nn, ang, jac, ab, need)

    @njit
    def searches(n, pos, phi, geo, out, e, nn, s, pend, pl, ang, stuck):
        deep = 0.0
        for _ in range(n):
            segment_sagitta(s, pend, pl, ang, stuck, out.sag)
            deep += find_contacts(pos, phi, geo, 48, out, e, nn)[1]
        return deep

    sim.reset()
    sim.run(u[:3000])
    b, d = sim._base, sim._data
    shape = b.shape
    q = d.q.copy()
    kap = b.polarity * d.y
    n_st, nr, n_act = shape.s.size, q.shape[1], q.shape[0]
    pos, nu, tau = (np.zeros((n_act, n_st, 2)) for _ in range(3))
    ang = np.zeros((n_act, 4, shape.pc.size))
    vals = np.zeros(shape.lin_t.shape[1])
    jac, ab = np.zeros((n_act, n_st, nr, 2)), np.zeros((2, nr))
    stuck = np.zeros(n_act, dtype=np.bool_)
    tips = np.zeros((n_act, n_st), dtype=np.bool_)
    tips[:, -2:] = True                    # a contact at the tip: the last two stations
    reps = 20000
    cases = (('place 4 strips (exact kinematics)', places,
              (shape, q, kap, b.clamp, b.e_dir, b.n_dir, pos, nu, tau, vals, ang)),
             ('jacobians of 4 strips at their tips', jacobians,
              (shape, b.e_dir, b.n_dir, ang, jac, ab, tips)),
             ('contact search (rotor and strip pairs)', searches,
              (d.pos, sim.state.rotor_angle_rad, b.geo, d.ahead, b.e_dir, b.n_dir, shape.s,
               shape.pend, shape.pl, ang, stuck)))
    print(f'where the time goes ({n_act} strips, {shape.pc.size} pieces, {n_st} stations, '
          f'{nr} modal coordinates; the step places every strip once, those in contact '
          'once more, and takes the jacobian of those with contact candidates):')
    for name, fn, args in cases:
        fn(10, *args)
        t = timed(lambda fn=fn, args=args: fn(reps, *args), repeat=3) / reps * 1e6
        print(f'  {name:<44} {t:6.2f} us ({t / step_us:.0%} of a step)')
    rest = np.zeros_like(u)
    t = timed(lambda: (sim.reset(), sim.run(rest))) / u.shape[0] * 1e6
    print(f'  {"the whole step at 0 V (no contact, no solve)":<44} {t:6.2f} us '
          f'({t / step_us:.0%} of a step: what every step costs; the rest is the contact)')


START_OFFSETS_DEG = (0.0, 30.0, 60.0)   # 90 deg is the motor's symmetry: a stage later


def shifted(base, offset_deg):
    """Return ``base`` with its rotor started ``offset_deg`` further on."""
    return dataclasses.replace(base, rotor_dynamics=dataclasses.replace(
        base.rotor_dynamics, initial_angle_rad=base.rotor_dynamics.initial_angle_rad
        + np.radians(offset_deg)))


def started_clear(base, sim):
    """Return a simulator of ``base`` started at the nearest clear angle, or None."""
    from ipmc_motor_ros.model.errors import StartInsideRotorError
    try:
        return mm.simulator_started_clear(base, max_shift_deg=59, strip_model=sim.strip_model)
    except StartInsideRotorError:
        return None


if __name__ == '__main__':
    main()
