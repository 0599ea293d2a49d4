"""Actuator integrator cost and accuracy, side by side on one 60 s trajectory.

Four actuators on the motor drive (1.0 V sine, Ts = 12.5 s, phases 0/180/180/0 deg),
output every 1 ms. Compared in one run:

* the fixed-step Heun integrator (compiled loop, and ``ActuatorSimulator.step`` from Python),
* the floor: one bare evaluation of the right-hand side per millisecond (compiled, in the
  same compiled loop; and the public numpy ``actuator_rhs`` called from Python),
* ``scipy.integrate.solve_ivp`` (LSODA) at the same accuracy (0.1 % of peak), with the
  loosest rtol that meets it, against a Radau reference at rtol 1e-10.

Usage: python benchmarks/bench_actuator.py [--duration S]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model.motor import load_motor_config


@njit(cache=True)
def _rhs_floor(v, y, u_series, p, dv, dy):
    acc = 0.0
    for k in range(u_series.shape[0]):
        act.rhs_arrays(v, y, u_series[k], p, dv, dy, False)
        acc += dv[0]
    return acc


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, default=60.0)
    args = ap.parse_args()
    params = act.load_actuator_params()
    cfg = load_motor_config('paper_stepping')      # the motor's step, the paper's drive
    dt, ts = cfg.time_step_s, cfg.drive.period_s
    phases = np.array(cfg.drive.phase_offsets_rad)
    n = int(round(args.duration / dt))
    t_mid = (np.arange(n) + 0.5) * dt
    u = np.sin(2 * np.pi * t_mid[:, None] / ts + phases[None, :])
    t_out = dt * np.arange(1, n + 1)

    sim = act.ActuatorSimulator(params, 4)
    sim.run(u[:10], dt)          # compile
    t_heun, tr = best_of(lambda: (sim.reset(), sim.run(u, dt))[1])

    def per_step():
        s = act.ActuatorSimulator(params, 4)
        for k in range(n):
            s.step(dt, u[k])
    t_step, _ = best_of(per_step, repeat=1)

    p = params.coefficients()
    v0, y0 = np.full(4, 0.3), np.full(4, 1.0)
    dv, dy = np.empty(4), np.empty(4)
    _rhs_floor(v0, y0, u[:10], p, dv, dy)
    t_floor, _ = best_of(lambda: _rhs_floor(v0, y0, u, p, dv, dy))
    x0 = np.concatenate([v0, y0])
    t_floor_py, _ = best_of(lambda: [act.actuator_rhs(0.0, x0, u[k], params)
                                     for k in range(n)], repeat=1)

    def u_of_t(t):
        return np.sin(2 * np.pi * t / ts + phases)

    def rhs(t, x):
        return act.actuator_rhs(t, x, u_of_t(t), params)

    ref = solve_ivp(rhs, (0, args.duration), np.zeros(8), method='Radau', rtol=1e-10,
                    atol=1e-13, t_eval=t_out)
    peak_v = np.max(np.abs(ref.y[:4]))
    peak_y = np.max(np.abs(ref.y[4:]))

    def err_of(v, y):
        return max(np.max(np.abs(v - ref.y[:4].T)) / peak_v,
                   np.max(np.abs(y - ref.y[4:].T)) / peak_y)

    err_heun = err_of(tr['polymer_voltage_v'], tr['curvature_1pm'])
    chosen = None
    for rtol in (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6):
        sol = solve_ivp(rhs, (0, args.duration), np.zeros(8), method='LSODA', rtol=rtol,
                        atol=1e-9, t_eval=t_out)
        e = err_of(sol.y[:4].T, sol.y[4:].T)
        if e <= 1e-3:
            chosen = (rtol, e)
            break
    t_lsoda, sol = best_of(lambda: solve_ivp(rhs, (0, args.duration), np.zeros(8),
                                             method='LSODA', rtol=chosen[0], atol=1e-9,
                                             t_eval=t_out), repeat=2)

    per_ms = 1e6 / n
    print(f'# 4 actuators, {args.duration:g} s at 1 ms output ({n} steps), best of runs')
    print(f'{"method":<52} {"total [s]":>10} {"per sim ms [us]":>16} {"ratio":>8}')
    rows = [
        ('fixed-step Heun, compiled loop (ActuatorSimulator.run)', t_heun),
        ('fixed-step Heun, ActuatorSimulator.step from Python', t_step),
        ('floor: 1 compiled RHS evaluation per ms', t_floor),
        ('floor: public numpy actuator_rhs per ms (Python)', t_floor_py),
        (f'solve_ivp LSODA rtol={chosen[0]:g} (error {chosen[1]:.1e})', t_lsoda),
    ]
    for name, t in rows:
        print(f'{name:<52} {t:10.4f} {t * per_ms:16.3f} {t / t_heun:8.2f}')
    print(f'Heun error vs Radau rtol 1e-10: {err_heun:.2e} of peak (goal <= 1e-3)')
    print(f'LSODA / Heun time ratio: {t_lsoda / t_heun:.1f}x; '
          f'Heun / floor: {t_heun / t_floor:.1f}x')
    print(f'goal: <= 5 us per simulated ms -> {"met" if t_heun * per_ms <= 5 else "NOT met"}')


if __name__ == '__main__':
    main()
