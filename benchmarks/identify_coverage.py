"""How often the 95 % intervals of ``identify`` hold the truth, over many noise draws.

Data: three 30 s runs of one strip (square 1 V and 2 V, Ts 15 s; sine 3 V, 10 s), made
from Table 1 changed by 10-50 % (the tests' ``TRUE_CHANGES``), solved 20 times finer than
sampled at 100 Hz, with white noise of 1 % of each channel's peak. For each seed the fit
runs with every parameter free by default; per parameter the script prints how often it
was fitted, how often its interval held the truth, its median half width and its median
error. A correct interval holds the truth in about 95 % of the draws.

Usage: python benchmarks/identify_coverage.py [--seeds N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model import identify as idf
from ipmc_motor_ros.model.waveforms import sample_waveform

TRUE_CHANGES = {'resistance_ohm': 42.0, 'leakage_y2_a_per_v2': 1.5e-4,
                'leakage_y3_a_per_v3': 4.0e-4, 'anion_concentration_mol_per_m3': 1300.0,
                'youngs_modulus_pa': 5.0e8, 'mechanical_time_constant_s': 0.9}
RUNS = (('square', 1.0, 15.0), ('square', 2.0, 15.0), ('sine', 3.0, 10.0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=30)
    args = ap.parse_args()
    start = act.load_actuator_params()
    truth = idf._with(start, TRUE_CHANGES)
    dt = 0.01
    stats: dict[str, list[tuple[bool, float, float]]] = {n: [] for n in idf.PARAMETERS}
    t0 = time.perf_counter()
    for seed in range(args.seeds):
        data = [idf.synthetic_measurement(
            truth, f'{k}-{a:g}V', sample_waveform(k, a, ts, 3000, dt), dt,
            seed=1000 * seed + i) for i, (k, a, ts) in enumerate(RUNS)]
        result = idf.identify(data, start)
        for n, e in result.estimates.items():
            if e.free:
                true = idf.start_value(truth, n)
                stats[n].append((e.low <= true <= e.high, e.half_width, e.value / true - 1))
    wall = time.perf_counter() - t0
    print(f'{args.seeds} fits in {wall:.0f} s ({wall / args.seeds:.1f} s each)')
    print(f'{"parameter":<34} fitted  in 95 % CI  median half width  median |error|')
    total = inside = 0
    for n, rows in stats.items():
        if not rows:
            print(f'{n:<34} {0:>6}')
            continue
        hit = sum(r[0] for r in rows)
        total += len(rows)
        inside += hit
        print(f'{n:<34} {len(rows):>6}  {100 * hit / len(rows):>7.0f} %  '
              f'{100 * np.median([r[1] for r in rows]):>14.3g} %  '
              f'{100 * np.median([abs(r[2]) for r in rows]):>11.3g} %')
    print(f'all intervals: {inside}/{total} hold the truth ({100 * inside / max(1, total):.1f} %)')


if __name__ == '__main__':
    main()
