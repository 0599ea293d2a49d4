"""Run a study's points on Dask: a local cluster by default, or an existing one.

Every point is one task (``point.evaluate``, which never raises); rows are written as the
tasks finish, in whatever order, and the final table is sorted by point index. A worker
that dies mid-task has its task run again elsewhere (Dask's own rescheduling); a task that
kills its workers repeatedly is recorded as a failed point. ``resume`` skips the points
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
    evaluate,
    failed_row,
)
from .results import ResultsTable
from .spec import StudyError, StudySpec, expand


@dataclass(frozen=True)
class StudyRun:
    """What a study run did."""

    out: Path
    points: int
    run: int          # points evaluated by this run
    skipped: int      # already in the table (resume)
    failed: int       # of all points in the table
    workers: int


def columns(spec: StudySpec) -> list[str]:
    """Return the table's columns: index, the varied parameters, the metrics."""
    return ['index', *spec.parameters, *METRICS]


def prepare(spec: StudySpec) -> tuple[Any, list[Any]]:
    """Validate the whole study before anything runs; return (documents, points)."""
    docs = base_documents(spec)
    check_paths(spec, docs)
    points = expand(spec, base_values(spec, docs))
    check_points(spec, docs, points)
    return docs, points


def _same(a: Any, b: Any) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    except (TypeError, ValueError):
        return a == b


#: Worker settings of the local cluster. A point is ~70 ms of compiled and Python work in
#: the worker's task thread; Dask's defaults slowed it by 20-45 % (benchmarks/bench_sweep.py,
#: one task looping over 24 points: 92 ms a point against 65 ms in a plain process): its
#: statistical profiler samples every thread every 10 ms, its system and memory monitors
#: call psutil from the event loop every 0.5 and 0.1 s (GIL hand-overs), and a malloc trim
#: threshold of 64 KiB returns every freed trace array to the OS. With these, 64-69 ms
#: against 61-63 ms. Start remote workers with the same (docs/studies.md).
WORKER_CONFIG = {
    'distributed.worker.profile.enabled': False,
    'distributed.admin.system-monitor.interval': '5s',
    'distributed.worker.memory.monitor-interval': '5s',
    'distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_': 128 << 20,
}


def local_cluster(workers: int | None = None) -> Any:
    """Return a local Dask cluster: ``workers`` processes (default one per core), 1 thread."""
    import dask
    from distributed import LocalCluster

    n = workers or os.cpu_count() or 1
    with dask.config.set(WORKER_CONFIG):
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
              cache_dir: str | None = None,
              on_row: Callable[[dict[str, Any]], None] | None = None) -> StudyRun:
    """Run every point of ``spec`` not yet in ``out``; return what was done."""
    docs, points = prepare(spec)
    table = ResultsTable(out, columns(spec), resume)
    by_index = {p.index: p for p in points}
    for row in table.done:
        p = by_index.get(int(row['index']))
        if p is None or not all(_same(row.get(k), v) for k, v in p.values):
            table.close()
            raise StudyError(f'{table.out}: point {row["index"]} is not this spec\'s; give '
                             'another --out')
    done = {int(r['index']) for r in table.done}
    todo = [p for p in points if p.index not in done]
    failed = sum(bool(r.get('failed')) for r in table.done)
    n_workers = 0
    try:
        if todo:
            client = _client(scheduler, workers)
            try:
                n_workers = len(client.scheduler_info(n_workers=-1)['workers'])
                failed += _run(client, spec, docs, todo, table, progress, cache_dir, on_row)
            finally:
                cluster = getattr(client, 'cluster', None)
                client.close()
                if cluster is not None and not scheduler:
                    cluster.close()
    finally:
        table.close()
    return StudyRun(out=table.out, points=len(points), run=len(todo), skipped=len(done),
                    failed=failed, workers=n_workers)


def _run(client: Any, spec: StudySpec, docs: Any, todo: list[Any], table: ResultsTable,
         progress: bool, cache_dir: str | None,
         on_row: Callable[[dict[str, Any]], None] | None) -> int:
    from distributed import as_completed
    from tqdm import tqdm

    spec_f, docs_f = client.scatter([spec, docs], broadcast=True)
    futures = {client.submit(evaluate, spec_f, docs_f, p, cache_dir, pure=False): p
               for p in todo}
    failed = 0
    bar = tqdm(total=len(todo), desc=spec.name, unit='point', disable=not progress,
               dynamic_ncols=True)
    try:
        for fut in as_completed(futures):
            p = futures[fut]
            try:
                row = fut.result()
            except Exception as exc:  # noqa: BLE001  (a task that kept killing its workers)
                row = failed_row(p, f'{type(exc).__name__}: {exc}')
            table.add(row)
            failed += bool(row['failed'])
            if on_row is not None:
                on_row(row)
            bar.update(1)
            bar.set_postfix(failed=failed, refresh=False)
    finally:
        bar.close()
        for fut in futures:
            fut.cancel()
    return failed
