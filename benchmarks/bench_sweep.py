"""Study throughput on Dask: 1 and 2 local workers, and the engine's per-point overhead.

Prints, for a study of N points of 10 simulated seconds each (paper_stepping, a grid over
the period and the tilt), the time of:

* the plain loop: every point evaluated in this process, one after the other;
* the study on a local cluster of 1 and of 2 worker processes, started once and warmed
  (each timed run: connect, validate the spec, run every point, write the table);
* speed-up 2 vs 1 workers (goal >= 1.7x on this 2-core machine);
* the engine's overhead per point (goal <= 5 %): the wall time of the points on one worker
  against the time spent inside their tasks, in the same run (the host's speed drifts by
  tens of percent over a minute, which a comparison of separate runs would carry), and
  also, for reference, one worker against the plain loop.

Run by hand (python benchmarks/bench_sweep.py [--points N] [--repeats R]); the machine is
shared and noisy: the rounds are interleaved and the best of each kept, so compare the
ratios of one run.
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


def time_study(spec, cluster, tmp: Path) -> float:
    """Return the wall time of one study run on ``cluster`` (connect, validate, run, write)."""
    t0 = time.perf_counter()
    engine.run_study(spec, tmp / f'r{time.monotonic_ns()}.csv',
                     scheduler=cluster.scheduler_address, progress=False)
    return time.perf_counter() - t0


def time_plain(spec, docs, points) -> float:
    """Return the time of evaluating every point in this process, one by one."""
    t0 = time.perf_counter()
    for p in points:
        evaluate(spec, docs, p)
    return time.perf_counter() - t0


def timed_evaluate(spec, docs, point):
    """Evaluate ``point`` and return the time it took inside the worker."""
    t0 = time.perf_counter()
    evaluate(spec, docs, point)
    return time.perf_counter() - t0


def in_task_overhead(spec, cluster, repeats: int) -> tuple[float, float]:
    """Return (wall, in-task) seconds of the points on ``cluster``.

    Submitted as the engine does (scattered spec, one task a point, results as they
    complete): the difference is what Dask adds, measured in one run, whatever the host's
    speed.
    """
    from distributed import Client, as_completed

    docs, points = engine.prepare(spec)
    best = (float('inf'), 0.0)
    with Client(cluster.scheduler_address) as client:
        s, d = client.scatter([spec, docs], broadcast=True)
        for _ in range(repeats):
            t0 = time.perf_counter()
            futs = [client.submit(timed_evaluate, s, d, p, pure=False) for p in points]
            inside = sum(f.result() for f in as_completed(futs))
            wall = time.perf_counter() - t0
            if wall - inside < best[0] - best[1]:
                best = (wall, inside)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--points', type=int, default=48)
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    spec = study(args.points)
    one_point = spec_from_mapping({**_mapping(spec), 'grid': {
        'stator.tilt_deg': {'values': [6.0]}, 'drive.period_s': {'values': [9.0]}}})
    prepared = {'study': engine.prepare(spec), 'one': engine.prepare(one_point)}
    n = len(prepared['study'][1])
    best: dict[tuple[str, str], float] = {}

    def keep(label: str, k: str, t: float) -> None:
        best[label, k] = min(best.get((label, k), float('inf')), t)

    # the plain loop first, alone: a cluster's scheduler and client run in this process and
    # would slow it (their event loops take the GIL from the loop)
    evaluate(spec, prepared['study'][0], prepared['study'][1][0])
    for _ in range(args.repeats):
        for k, s in (('study', spec), ('one', one_point)):
            keep('plain', k, time_plain(s, *prepared[k]))
    with engine.local_cluster(1) as one, engine.local_cluster(2) as two, \
            tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        for c in (one, two):                       # warm every worker
            time_study(spec, c, tmp)
        for _ in range(args.repeats):              # interleaved rounds, best of each
            for k, s in (('study', spec), ('one', one_point)):
                keep('1 worker', k, time_study(s, one, tmp))
                keep('2 workers', k, time_study(s, two, tmp))
        wall, inside = in_task_overhead(spec, one, args.repeats)
    print(f'{n} points of {spec.duration_s:g} simulated s (paper_stepping), best of '
          f'{args.repeats} rounds')
    fixed = best['1 worker', 'one'] - best['plain', 'one']
    for label in ('plain', '1 worker', '2 workers'):
        t = best[label, 'study']
        print(f'{label:<10} {t:6.2f} s ({t / n * 1e3:6.1f} ms per point)')
    print(f'fixed cost of a study run (connect, validate, write; a 1-point study minus the '
          f'point): {fixed:.2f} s')
    speedup = best['1 worker', 'study'] / best['2 workers', 'study']
    print(f'speed-up 2 vs 1 workers: {speedup:.2f}x (goal >= 1.7x)')
    per = (best['1 worker', 'study'] - fixed) / best['plain', 'study'] - 1
    total = best['1 worker', 'study'] / best['plain', 'study'] - 1
    print(f'Dask per point on 1 worker, wall vs time inside the tasks: '
          f'{(wall - inside) / n * 1e3:.1f} ms of {inside / n * 1e3:.1f} ms, '
          f'{(wall / inside - 1) * 100:+.1f} % (goal <= 5 %)')
    print(f'1 worker vs the plain loop in this process: {per * 100:+.1f} % per point '
          f'({total * 100:+.1f} % with the fixed cost; this compares two processes, so the '
          'host\'s speed drift between the rounds enters it)')


def _mapping(spec) -> dict:
    return {'name': spec.name, 'model_config': spec.model_config,
            'duration_s': spec.duration_s}


if __name__ == '__main__':
    main()
