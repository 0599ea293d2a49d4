"""Run a study's points on Dask: a local cluster by default, or an existing one.

A task evaluates a few consecutive points (``point.evaluate_all``; ``point.evaluate`` never
raises), about ``TASK_STEPS`` time steps of them, so that Dask's cost per task stays a small
part of the work (a point of 10 simulated s is ~70 ms here, and a task costs its worker
~5 ms); rows are written as the tasks finish, in whatever order, and the final table is
sorted by point index. A worker that dies mid-task has its task run again elsewhere (Dask's
own rescheduling); a task that kills its workers repeatedly is split into one task a point,
and a point that still does is recorded as failed. ``resume`` skips the points
already in the table (each must match the spec's value for that index).
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from .point import (
    METRICS,
    base_documents,
    base_values,
    check_paths,
    check_points,
    evaluate_all,
    failed_row,
)
from .results import ResultsTable
from .spec import Point, StudyError, StudySpec, expand


@dataclass(frozen=True)
class StudyRun:
    """What a study run did."""

    out: Path
    points: int
    run: int          # points evaluated by this run
    skipped: int      # already in the table (resume)
    failed: int       # of all points in the table
    workers: int


def identity(spec: StudySpec, docs: Any) -> dict[str, Any]:
    """Return what a resumed table must agree on besides its points' values."""
    return {'name': spec.name, 'documents': docs.identity(), 'duration_s': spec.duration_s,
            'duration_periods': spec.duration_periods, 'start': spec.start,
            'seed': spec.seed}


def columns(spec: StudySpec) -> list[str]:
    """Return the table's columns: index, the varied parameters, the metrics."""
    return ['index', *spec.parameters, *METRICS]


@dataclass(frozen=True)
class Prepared:
    """A validated study: its base documents, its points and their time steps."""

    docs: Any
    points: list[Point]
    steps: list[int]


def prepare(spec: StudySpec) -> Prepared:
    """Validate the whole study before anything runs."""
    docs = base_documents(spec)
    check_paths(spec, docs)
    points = expand(spec, base_values(spec, docs))
    return Prepared(docs, points, check_points(spec, docs, points))


#: Time steps a task aims at: 4 points of 10 simulated s at 1 ms, ~0.3 s of work here.
TASK_STEPS = 40_000


def tasks(points: list[Point], steps: list[int], workers: int,
          task_steps: int | None = None) -> list[list[Point]]:
    """Group consecutive points into tasks of about ``task_steps`` steps each.

    Towards the end the tasks get smaller (a task aims at no more than the work left over
    twice the workers), so that the workers finish together: the last tasks are single
    points. A task closes at the point that brings it to its aim.
    """
    cap = task_steps or TASK_STEPS
    left = sum(steps)
    out: list[list[Point]] = []
    group: list[Point] = []
    total = 0
    aim = min(cap, left / (2 * max(workers, 1)))
    for p, n in zip(points, steps):
        group.append(p)
        total += n
        if total >= aim:
            out.append(group)
            left -= total
            group, total = [], 0
            aim = min(cap, left / (2 * max(workers, 1)))
    if group:
        out.append(group)
    return out


def _same(a: Any, b: Any) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    except (TypeError, ValueError):
        return a == b


#: Settings of the local cluster: less of Dask's background work, which shares the cores
#: with the points. By default a worker's statistical profiler samples every thread every
#: 10 ms, its system and memory monitors call psutil from the event loop every 0.5 and
#: 0.1 s, a 64 KiB malloc trim threshold returns every freed trace array to the OS, and
#: every process (scheduler, workers, the client in this one) ticks its event loop monitor
#: every 20 ms and the scheduler balances work every 100 ms: an idle scheduler and client
#: took 4-5 % of a core, 1.5-2 % with these. A point on one worker against a plain loop on
#: the same core (benchmarks/bench_sweep.py): +1.5 and +2.7 % with these, -3.6 and +5.6 %
#: with Dask's defaults, a difference within this host's noise. Start remote workers with
#: the same (docs/studies.md).
CLUSTER_CONFIG = {
    'distributed.worker.profile.enabled': False,
    'distributed.admin.system-monitor.interval': '5s',
    'distributed.worker.memory.monitor-interval': '5s',
    'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': 128 << 20,
    'distributed.admin.tick.interval': '1s',
    'distributed.scheduler.work-stealing-interval': '1s',
}


def local_cluster(workers: int | None = None) -> Any:
    """Return a local Dask cluster: ``workers`` processes (default one per core), 1 thread."""
    import dask
    from distributed import LocalCluster

    n = workers or os.cpu_count() or 1
    with dask.config.set(CLUSTER_CONFIG):
        return LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                            dashboard_address=None, silence_logs=logging.ERROR)


def _client(scheduler: str | None, workers: int | None) -> Any:
    from distributed import Client

    if scheduler:
        try:
            return Client(scheduler, timeout='20s')
        except OSError as exc:
            raise StudyError(f'--scheduler {scheduler}: cannot connect ({exc})') from None
    return Client(local_cluster(workers))


def run_study(spec: StudySpec, out: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, resume: bool = False, progress: bool = True,
              cache_dir: str | None = None, task_steps: int | None = None,
              on_row: Callable[[dict[str, Any]], None] | None = None) -> StudyRun:
    """Run every point of ``spec`` not yet in ``out``; return what was done.

    ``task_steps``: the time steps a task aims at (default ``TASK_STEPS``; 1: a task a point).
    """
    study = prepare(spec)
    points = study.points
    table = ResultsTable(out, columns(spec), resume, identity(spec, study.docs))
    by_index = {p.index: p for p in points}
    for row in table.done:
        p = by_index.get(int(row['index']))
        if p is None or not all(_same(row.get(k), v) for k, v in p.values):
            table.close()
            raise StudyError(f'{table.out}: point {row["index"]} is not this spec\'s; give '
                             'another --out')
    done = {int(r['index']) for r in table.done}
    todo = [(p, n) for p, n in zip(points, study.steps) if p.index not in done]
    failed = sum(bool(r.get('failed')) for r in table.done)
    n_workers = 0
    try:
        if todo:
            client = _client(scheduler, workers)
            try:
                n_workers = len(client.scheduler_info(n_workers=-1)['workers'])
                groups = tasks([p for p, _ in todo], [n for _, n in todo], n_workers,
                               task_steps)
                failed += _run(client, spec, study.docs, groups, table, progress, cache_dir,
                               on_row)
            finally:
                cluster = getattr(client, 'cluster', None)
                client.close()
                if cluster is not None and not scheduler:
                    cluster.close()
    finally:
        table.close()
    return StudyRun(out=table.out, points=len(points), run=len(todo), skipped=len(done),
                    failed=failed, workers=n_workers)


def _run(client: Any, spec: StudySpec, docs: Any, groups: list[list[Point]],
         table: ResultsTable, progress: bool, cache_dir: str | None,
         on_row: Callable[[dict[str, Any]], None] | None) -> int:
    from distributed import as_completed
    from tqdm import tqdm

    spec_f, docs_f = client.scatter([spec, docs], broadcast=True)

    def submit(group: list[Point]) -> Any:
        fut = client.submit(evaluate_all, spec_f, docs_f, group, cache_dir, pure=False)
        futures[fut] = group
        return fut

    futures: dict[Any, list[Point]] = {}
    pending = as_completed([submit(g) for g in groups])
    failed = 0
    bar = tqdm(total=sum(map(len, groups)), desc=spec.name, unit='point',
               disable=not progress, dynamic_ncols=True)
    try:
        for fut in pending:
            group = futures.pop(fut)
            try:
                rows = fut.result()
            except Exception as exc:  # noqa: BLE001  (a task that kept killing its workers)
                if len(group) > 1:        # find which point does it: one task a point
                    for p in group:
                        pending.add(submit([p]))
                    continue
                rows = [failed_row(group[0], f'{type(exc).__name__}: {exc}')]
            for row in rows:
                table.add(row)
                failed += bool(row['failed'])
                if on_row is not None:
                    on_row(row)
            bar.update(len(rows))
            bar.set_postfix(failed=failed, refresh=False)
    finally:
        bar.close()
        for fut in futures:
            fut.cancel()
    return failed
