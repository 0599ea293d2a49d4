"""Study throughput on Dask: 1 and 2 local workers, and the engine's per-point overhead.

Prints, for a study of N points of 10 simulated seconds each (paper_stepping, a grid over
the period and the tilt):

* the plain loop: every point evaluated in this process, one after the other;
* the study on a local cluster of 1 and of 2 worker processes (cluster start-up excluded:
  the time from the first submitted point to the last row written);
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


def timed_study(spec, workers: int) -> float:
    """Return the wall time from the first point submitted to the last row written."""
    marks = []
    orig = engine._run

    def run(client, *args, **kwargs):
        client.run(lambda: None)                    # workers up and importable
        t0 = time.perf_counter()
        out = orig(client, *args, **kwargs)
        marks.append(time.perf_counter() - t0)
        return out

    engine._run = run
    try:
        with tempfile.TemporaryDirectory() as tmp:
            # a first study warms every worker (imports, compiled kernels, strip cache)
            engine.run_study(spec, Path(tmp) / 'warm.csv', workers=workers, progress=False)
            marks.clear()
            engine.run_study(spec, Path(tmp) / 'r.csv', workers=workers, progress=False)
    finally:
        engine._run = orig
    return marks[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--points', type=int, default=24)
    args = ap.parse_args()
    spec = study(args.points)
    docs, points = engine.prepare(spec)
    evaluate(spec, docs, points[0])                    # compile / load caches
    t0 = time.perf_counter()
    for p in points:
        evaluate(spec, docs, p)
    plain = time.perf_counter() - t0
    one = timed_study(spec, 1)
    two = timed_study(spec, 2)
    n = len(points)
    print(f'{n} points of {spec.duration_s:g} simulated s (paper_stepping)')
    print(f'plain loop in this process: {plain:7.2f} s  ({plain / n * 1e3:6.1f} ms/point)')
    print(f'study, 1 worker:            {one:7.2f} s  ({one / n * 1e3:6.1f} ms/point)')
    print(f'study, 2 workers:           {two:7.2f} s  ({two / n * 1e3:6.1f} ms/point)')
    print(f'speed-up 2 vs 1 workers: {one / two:.2f}x (goal >= 1.7x)')
    print(f'engine overhead, 1 worker vs plain loop: {(one / plain - 1) * 100:+.1f} % '
          '(goal <= 5 %)')


if __name__ == '__main__':
    main()
