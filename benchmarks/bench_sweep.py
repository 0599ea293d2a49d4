"""Study throughput on Dask: 1 and 2 local workers, and the engine's per-point overhead.

Prints, for a study of N points of 10 simulated seconds each (paper_stepping, a grid over
the period and the tilt), the wall time of:

* the plain loop: every point evaluated one after the other in a process of its own
  (started once and warmed, like a worker; it waits while the clusters run);
* two plain loops at once, one a core, over half the points each: what this host gives
  two processes, the ceiling of a two-worker cluster;
* the study on a local cluster of 1 and of 2 worker processes (started once and warmed;
  each timed run connects, validates the spec, runs every point and writes the table);
* with ``--a-task-a-point``, one worker again with a task a point instead of tasks of
  ``engine.TASK_STEPS`` steps;
* with ``--dask-defaults``, also one worker with Dask's default worker settings instead of
  ``engine.CLUSTER_CONFIG``.

This host's speed drifts by tens of percent, even twofold, within a minute, and its two
cores differ (the same loop took 71 ms a point on one and 142 ms on the other in the same
minute). So the plain loop and the one-worker clusters run pinned to core 1, this process
(the clusters' schedulers and the client) to core 0; the runs are interleaved round by
round (the order rotated each round); and every figure is the median over the rounds of a
ratio between runs of the same round:

* speed-up 2 vs 1 workers (goal >= 1.7x on this 2-core machine), beside the two plain
  loops' speed-up over one;
* the engine's overhead against the plain loop over the same points, on one worker
  (goal <= 5 % for points of 10 simulated seconds): with the study's fixed cost (connect,
  scatter, write; a 1-point study less the plain point), and per point without it.

Run by hand: python benchmarks/bench_sweep.py [--points N] [--repeats R] [--a-task-a-point]
[--dask-defaults]. Short rounds (48 points, 2-5 s a run) and many of them keep the drift
within a round small.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ipmc_motor_ros.studies import engine  # noqa: E402
from ipmc_motor_ros.studies.point import evaluate  # noqa: E402
from ipmc_motor_ros.studies.spec import spec_from_mapping  # noqa: E402


def study(n_points: int, name: str = 'bench'):
    """Return a grid study of ``n_points`` (even; 1 gives a one-point study)."""
    if n_points == 1:
        grid = {'stator.tilt_deg': {'values': [6.0]}, 'drive.period_s': {'values': [9.0]}}
    else:
        grid = {'stator.tilt_deg': {'values': [6.0, 6.5]},
                'drive.period_s': {'start': 9.0, 'stop': 16.0, 'count': n_points // 2}}
    return spec_from_mapping({'name': name, 'model_config': 'paper_stepping',
                              'duration_s': 10.0, 'grid': grid})


def plain_loop(conn, sizes: list[int]) -> None:
    """Serve timed plain loops over the points of ``study(n)``, one per request ``n``."""
    prepared = {n: engine.prepare(study(n)) for n in sizes}
    while (n := conn.recv()) is not None:
        spec, s = study(n), prepared[n]
        t0 = time.perf_counter()
        for p in s.points:
            evaluate(spec, s.docs, p)
        conn.send(time.perf_counter() - t0)


def pin(cpu: int) -> None:
    """Pin every thread of this process to ``cpu``."""
    for tid in os.listdir('/proc/self/task'):
        try:
            os.sched_setaffinity(int(tid), {cpu})
        except ProcessLookupError:      # a thread that has just ended
            pass


def time_study(spec, cluster, tmp: Path, task_steps: int | None = None) -> float:
    """Return the wall time of one study run on ``cluster``."""
    t0 = time.perf_counter()
    engine.run_study(spec, tmp / f'r{time.monotonic_ns()}.csv',
                     scheduler=cluster.scheduler_address, progress=False,
                     task_steps=task_steps)
    return time.perf_counter() - t0


def default_cluster():
    """Return a 1-worker local cluster with Dask's default worker settings."""
    import logging

    from distributed import LocalCluster
    return LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                        dashboard_address=None, silence_logs=logging.ERROR)


def _plain_servers(sizes: list[int]) -> list:
    """Start the plain loop's two processes: on core 1, and a second one on core 0."""
    servers = []
    for cpu in (1, 0):
        conn, child = mp.get_context('spawn').Pipe()
        proc = mp.get_context('spawn').Process(target=plain_loop, args=(child, sizes),
                                               daemon=True)
        proc.start()
        os.sched_setaffinity(proc.pid, {cpu})
        servers.append((conn, proc))
    return servers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--points', type=int, default=48)
    ap.add_argument('--repeats', type=int, default=11)
    ap.add_argument('--a-task-a-point', action='store_true',
                    help='also time one worker with a task a point')
    ap.add_argument('--dask-defaults', action='store_true',
                    help='also time one worker with Dask\'s default worker settings')
    args = ap.parse_args()
    n = args.points - args.points % 4
    sizes = [n, 1, n // 2]
    servers = _plain_servers(sizes)

    def plain(k: int, processes: int = 1) -> float:
        t0 = time.perf_counter()
        for conn, _ in servers[:processes]:
            conn.send(k // processes)
        for conn, _ in servers[:processes]:
            conn.recv()
        return time.perf_counter() - t0

    for conn, _ in servers:                        # warm: compile caches, first point
        for k in sizes:
            conn.send(k)
            conn.recv()
    rounds: list[dict[tuple[str, int], float]] = []
    with engine.local_cluster(1) as one, engine.local_cluster(2) as two, \
            (default_cluster() if args.dask_defaults else _Null()) as dflt, \
            tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        runs = {'plain': 1, '1 worker': one, '2 workers': two, 'plain, 2 processes': 2}
        if args.a_task_a_point:
            runs['1 worker, a task a point'] = one
        if args.dask_defaults:
            runs['1 worker, Dask defaults'] = dflt
        from distributed import Client
        for c in (one, dflt):
            if c is not None:
                with Client(c.scheduler_address) as client:
                    client.run(pin, 1)
        pin(0)                                     # after the clusters: they inherit it
        for c in runs.values():                    # warm every worker
            if not isinstance(c, int):
                time_study(study(n), c, tmp)
        labels = list(runs)
        for r in range(args.repeats):
            times = {}
            for label in labels[r % len(labels):] + labels[:r % len(labels)]:
                for k in sizes[:2]:
                    c = runs[label]
                    steps = 1 if label.endswith('a task a point') else None
                    if isinstance(c, int):
                        times[label, k] = plain(k, c if k > 1 else 1)
                    else:
                        times[label, k] = time_study(study(k), c, tmp, steps)
            rounds.append(times)
    for conn, proc in servers:
        conn.send(None)
        proc.join(5)

    def med(f) -> float:
        return statistics.median(f(t) for t in rounds)

    print(f'{n} points of 10 simulated s (paper_stepping); medians over {args.repeats} '
          'interleaved rounds of ratios within a round')
    for label in runs:
        ms = med(lambda t, k=label: t[k, n]) / n * 1e3
        lo = min(t[label, n] for t in rounds) / n * 1e3
        hi = max(t[label, n] for t in rounds) / n * 1e3
        print(f'{label:<24} {ms:6.1f} ms a point (rounds {lo:.1f}-{hi:.1f})')
    print('the host\'s own, 2 plain processes (one a core, half the points each) vs 1: '
          f'{med(lambda t: t["plain", n] / t["plain, 2 processes", n]):.2f}x')
    print('2 workers\' throughput vs 2 plain processes\': '
          f'{med(lambda t: t["plain, 2 processes", n] / t["2 workers", n]):.2f}x')
    print(f'speed-up 2 vs 1 workers: '
          f'{med(lambda t: t["1 worker", n] / t["2 workers", n]):.2f}x (goal >= 1.7x); '
          'without the fixed cost of a study run (a 1-point study): '
          f'{med(lambda t: _less_fixed(t, "1 worker", n) / _less_fixed(t, "2 workers", n)):.2f}x')
    for label in [x for x in runs if x.startswith('1 worker')]:
        total = med(lambda t, k=label: t[k, n] / t['plain', n] - 1)
        fixed = med(lambda t, k=label: t[k, 1] - t['plain', 1])
        per = med(lambda t, k=label: (t[k, n] - (t[k, 1] - t['plain', 1])) / t['plain', n] - 1)
        print(f'{label} vs the plain loop: {per * 100:+.1f} % a point '
              f'(goal <= 5 %); {total * 100:+.1f} % with the fixed cost of a study run '
              f'({fixed:.2f} s)')


def _less_fixed(t: dict, label: str, n: int) -> float:
    return t[label, n] - t[label, 1]


class _Null:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


if __name__ == '__main__':
    main()
