"""Study throughput on Dask: 1 and 2 local workers, and the engine's per-point overhead.

Prints, for studies of N and 2N points of 10 simulated seconds each (paper_stepping, a grid
over the period and the tilt), the cost of one more point (the slope between the two) and
the fixed cost (connecting, validating the spec, writing the table), of:

* the plain loop: every point evaluated in this process, one after the other;
* the study on a local cluster of 1 and of 2 worker processes, started once and warmed
  (each timed run: connect, validate the spec, run every point, write the table);
* speed-up 2 vs 1 workers (goal >= 1.7x on this 2-core machine) and the overhead of the
  engine on one worker against the plain loop (goal <= 5 %).

Run by hand (python benchmarks/bench_sweep.py [--points N]); the machine is shared and
noisy, so compare the ratios of one run.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ipmc_motor_ros.studies import engine  # noqa: E402
from ipmc_motor_ros.studies.point import evaluate  # noqa: E402
from ipmc_motor_ros.studies.spec import spec_from_mapping  # noqa: E402


def study(n_points: int):
    periods = max(1, n_points // 2)
    return spec_from_mapping({
        'name': 'bench', 'model_config': 'paper_stepping', 'duration_s': 10.0,
        'grid': {'stator.tilt_deg': {'values': [6.0, 6.5]},
                 'drive.period_s': {'start': 9.0, 'stop': 16.0, 'count': periods}}})


def timed_study(spec, workers: int, repeats: int) -> float:
    """Return the best wall time of the study on a local cluster of ``workers``.

    The cluster is started once and warmed by a first study; each timed run includes the
    client's connection.
    """
    import logging

    from distributed import LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            tempfile.TemporaryDirectory() as tmp:
        engine.run_study(spec, Path(tmp) / 'warm.csv', scheduler=cluster.scheduler_address,
                         progress=False)
        best = float('inf')
        for k in range(repeats):
            t0 = time.perf_counter()
            engine.run_study(spec, Path(tmp) / f'r{k}.csv',
                             scheduler=cluster.scheduler_address, progress=False)
            best = min(best, time.perf_counter() - t0)
    return best


def plain_loop(spec, repeats: int) -> float:
    """Return the best time of evaluating every point in this process, one by one."""
    docs, points = engine.prepare(spec)
    evaluate(spec, docs, points[0])                    # compile / load caches
    best = float('inf')
    for _ in range(repeats):
        t0 = time.perf_counter()
        for p in points:
            evaluate(spec, docs, p)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--points', type=int, default=24)
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    small, large = study(args.points), study(2 * args.points)
    n = len(engine.expand(small))
    n2 = len(engine.expand(large))
    rows = {}
    for label, fn in (('plain loop in this process', lambda s: plain_loop(s, args.repeats)),
                      ('study, 1 worker', lambda s: timed_study(s, 1, args.repeats)),
                      ('study, 2 workers', lambda s: timed_study(s, 2, args.repeats))):
        t1, t2 = fn(small), fn(large)
        per = (t2 - t1) / (n2 - n)               # the slope: the cost of one more point
        rows[label] = per
        print(f'{label:<28} {n} points {t1:6.2f} s, {n2} points {t2:6.2f} s: '
              f'{per * 1e3:6.1f} ms per point, fixed {t1 - n * per:+.2f} s')
    plain, one, two = rows.values()
    print(f'speed-up 2 vs 1 workers, per point: {one / two:.2f}x (goal >= 1.7x)')
    print(f'engine overhead per point, 1 worker vs plain loop: {(one / plain - 1) * 100:+.1f} % '
          '(goal <= 5 %)')


if __name__ == '__main__':
    main()
