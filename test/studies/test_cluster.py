"""A study on a separately started Dask cluster: a scheduler and two workers as processes.

The same results as the local run; a worker killed mid-study and the study still
completing with every point. One cluster serves the module (its start is about 4 s); the
test that kills a worker is the module's last.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.studies import results as rs
from ipmc_motor_ros.studies.engine import prepare, run_study
from ipmc_motor_ros.studies.point import METRICS, evaluate
from ipmc_motor_ros.studies.spec import load_spec

pytestmark = pytest.mark.slow


def equal(a, b):
    """Whether two table cells are the same number (NaN equal to NaN) or value."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-12)
    return a == b

def _start(args, log):
    return subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


@pytest.fixture(scope='module')
def cluster(tmp_path_factory):
    """Yield (address, worker processes) of a scheduler and two one-thread workers."""
    tmp_path = tmp_path_factory.mktemp('dask')
    sched_file = tmp_path / 'scheduler.json'
    log = (tmp_path / 'dask.log').open('w')
    procs = [_start([sys.executable, '-m', 'distributed.cli.dask_scheduler', '--host',
                     '127.0.0.1', '--port', '0', '--no-dashboard', '--scheduler-file',
                     str(sched_file)], log)]
    deadline = time.monotonic() + 60.0
    address = None
    while address is None and time.monotonic() < deadline:
        assert procs[0].poll() is None, (tmp_path / 'dask.log').read_text()[-2000:]
        try:            # the scheduler writes the file: absent, then partly written
            address = json.loads(sched_file.read_text())['address']
        except (FileNotFoundError, json.JSONDecodeError, KeyError):
            time.sleep(0.1)
    assert address, 'no scheduler within 60 s'
    workers = [_start([sys.executable, '-m', 'distributed.cli.dask_worker', address,
                       '--nthreads', '1', '--nworkers', '1', '--no-dashboard',
                       '--name', f'w{i}'], log) for i in range(2)]
    procs += workers
    from distributed import Client
    with Client(address, timeout='30s') as c:
        c.wait_for_workers(2, timeout=60)
    yield address, workers
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
    log.close()


def spec_file(tmp_path, duration):
    body = {'name': 'cluster', 'model_config': 'paper_stepping', 'duration_s': duration,
            'grid': {'stator.tilt_deg': {'values': [6.0, 6.5]},
                     'drive.period_s': {'start': 8.0, 'stop': 16.0, 'count': 5}}}
    path = tmp_path / 'cluster.yaml'
    path.write_text(yaml.safe_dump(body))
    return load_spec(path)


def same(a, b):
    assert [r['index'] for r in a] == [r['index'] for r in b]
    for x, y in zip(a, b, strict=True):
        for k in METRICS:
            assert equal(x[k], y[k]), (x['index'], k)


def test_a_remote_cluster_gives_the_local_results(cluster, tmp_path, capsys):
    address, _ = cluster
    spec = spec_file(tmp_path, 6.0)
    remote = tmp_path / 'remote.parquet'
    assert main(['sweep', str(tmp_path / 'cluster.yaml'), '--scheduler', address,
                 '--out', str(remote), '--no-progress']) == 0      # as a user runs it
    assert '10 points (10 run on 2 workers, 0 already done), 0 failed' in \
        capsys.readouterr().out
    local = run_study(spec, tmp_path / 'local.parquet', workers=1, progress=False)
    same(rs.read_rows(remote), rs.read_rows(local.out))


def test_a_worker_killed_mid_study(cluster, tmp_path):
    # (the module's last test: it leaves the cluster one worker short)
    address, workers = cluster
    assert all(w.poll() is None for w in workers)
    spec = spec_file(tmp_path, 20.0)
    seen = []

    def on_row(row):
        seen.append(row['index'])
        if len(seen) == 2:                  # mid-study: kill one worker outright
            os.killpg(workers[0].pid, signal.SIGKILL)

    run = run_study(spec, tmp_path / 'killed.csv', scheduler=address, progress=False,
                    on_row=on_row)
    rows = rs.read_rows(run.out)
    assert workers[0].poll() is not None                 # it really died
    assert [r['index'] for r in rows] == list(range(10))  # every point, once
    assert run.failed == 0 and not any(r['failed'] for r in rows)
    # against each point evaluated here, in this process (no cluster, no kill)
    study = prepare(spec)
    same(rows, [evaluate(spec, study.docs, p) for p in study.points])
