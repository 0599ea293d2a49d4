"""Studies on a local Dask cluster: the table, identical results, failures, resume."""

import math

import pytest
import yaml

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.studies import results as rs
from ipmc_motor_ros.studies.engine import run_study
from ipmc_motor_ros.studies.point import METRICS, evaluate
from ipmc_motor_ros.studies.spec import StudyError, load_spec

pytestmark = pytest.mark.slow      # local clusters of worker processes (a few s each)


def equal(a, b):
    """Whether two table cells are the same number (NaN equal to NaN) or value."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-12)
    return a == b

SPEC = {'name': 'small', 'model_config': 'paper_stepping', 'duration_s': 7.0, 'seed': 5,
        'grid': {'stator.tilt_deg': {'values': [6.0, 6.5]},
                 'drive.period_s': {'values': [7.0, 14.0]}},
        'random': {'rotor.viscous_friction_nms': {'uniform': {'low': 5e-7, 'high': 2e-6}}}}


@pytest.fixture(scope='module')
def cluster():
    """Yield the scheduler address of a local cluster of two worker processes (the module).

    Its workers start once (a cluster and its workers' imports: about 3 s each time); the
    tests that run on it judge the study, not the cluster's start. The start of a cluster
    of ``workers`` processes by run_study itself: the first test and the killed sweep's CLI.
    """
    from ipmc_motor_ros.studies.engine import local_cluster
    with local_cluster(2) as c:
        yield c.scheduler_address


@pytest.fixture
def spec_path(tmp_path):
    path = tmp_path / 'small.yaml'
    path.write_text(yaml.safe_dump(SPEC))
    return path


def metrics_of(rows):
    return [{k: r[k] for k in ('index', *METRICS)} for r in rows]


def test_the_same_results_on_one_and_on_two_workers(spec_path, tmp_path, cluster):
    spec = load_spec(spec_path)
    one = run_study(spec, tmp_path / 'one.parquet', workers=1, progress=False)
    two = run_study(spec, tmp_path / 'two.csv', scheduler=cluster, progress=False)
    assert (one.points, one.run, one.workers, two.workers) == (4, 4, 1, 2)
    a, b = rs.read_rows(one.out), rs.read_rows(two.out)
    assert [r['index'] for r in a] == [0, 1, 2, 3]
    assert not rs.journal_path(one.out).exists()            # the Parquet file is finished
    for x, y in zip(metrics_of(a), metrics_of(b), strict=True):
        for k in x:
            assert equal(x[k], y[k]), k
    # and each row is what a plain call of the point gives
    from ipmc_motor_ros.studies.engine import prepare
    study = prepare(spec)
    docs, points = study.docs, study.points
    direct = evaluate(spec, docs, points[3])
    assert all(equal(direct[k], a[3][k]) for k in METRICS)
    # a 14 s period in 7 s makes one stage; the metrics mean what they say
    row = next(r for r in a if r['drive.period_s'] == 14.0 and r['stator.tilt_deg'] == 6.0)
    assert row['stages_expected'] == 1 and row['stages_made'] == 1 and not row['failed']
    assert row['deepest_penetration_m'] < 1e-6 and row['energy_per_stage_j'] > 0.0


def test_a_failing_point_is_recorded_and_the_study_goes_on(tmp_path, cluster):
    # tilt 3 deg: the strips reach into the rotor at rest, the simulator refuses the point
    body = {**SPEC, 'grid': {'stator.tilt_deg': {'values': [3.0, 6.0]}}, 'random': {}}
    path = tmp_path / 'fail.yaml'
    path.write_text(yaml.safe_dump(body))
    run = run_study(load_spec(path), tmp_path / 'fail.csv', scheduler=cluster, progress=False)
    rows = rs.read_rows(run.out)
    assert run.failed == 1 and len(rows) == 2
    bad, good = rows
    assert bad['failed'] and bad['error'].startswith('StartInsideRotorError') and \
        'into the rotor' in bad['error']
    assert not good['failed'] and good['stages_made'] >= 0


def test_resume_skips_what_is_done_and_refuses_another_study(spec_path, tmp_path, capsys,
                                                             cluster):
    out = tmp_path / 'study.parquet'
    spec = load_spec(spec_path)
    # an interrupted study: two rows in the journal, no Parquet file yet
    from ipmc_motor_ros.studies.engine import columns, identity, prepare
    study = prepare(spec)
    docs, points = study.docs, study.points
    table = rs.ResultsTable(out, columns(spec), resume=False, identity=identity(spec, docs))
    for p in points[:2]:
        table.add(evaluate(spec, docs, p))
    table._fh.close()                       # killed: never closed, the journal stays
    assert rs.journal_path(out).exists() and not out.exists()
    with pytest.raises(StudyError, match='--resume'):
        run_study(spec, out, scheduler=cluster, progress=False)
    run = run_study(spec, out, scheduler=cluster, progress=False, resume=True)
    assert (run.skipped, run.run) == (2, 2)
    assert [r['index'] for r in rs.read_rows(out)] == [0, 1, 2, 3]
    # the same file for another study: refused
    other = tmp_path / 'other.yaml'
    other.write_text(yaml.safe_dump({**SPEC, 'seed': 6}))
    rc = main(['sweep', str(other), '--out', str(out), '--resume', '--no-progress'])
    assert rc == 2 and "is another study's (seed differ)" in capsys.readouterr().err
    # the same study record but other values at an index: refused too
    other.write_text(yaml.safe_dump({**SPEC, 'grid': {**SPEC['grid'],
                                                      'stator.tilt_deg': {'values': [5.0, 6.5]}}}))
    rc = main(['sweep', str(other), '--out', str(out), '--resume', '--no-progress'])
    assert rc == 2 and "is not this spec's" in capsys.readouterr().err


def test_cli_runs_and_plots_a_study(spec_path, tmp_path, capsys, cluster):
    out = tmp_path / 'r.parquet'
    assert main(['sweep', str(spec_path), '--out', str(out), '--scheduler', cluster,
                 '--no-progress']) == 0
    assert '4 points (4 run on 2 workers, 0 already done), 0 failed' in capsys.readouterr().out
    assert main(['sweep', 'plot', str(out), '--out', str(tmp_path / 'fig')]) == 0
    pngs = sorted(p.name for p in (tmp_path / 'fig').glob('*.png'))
    assert pngs == ['map_stages_made.png', 'vs_drive_period_s.png',
                    'vs_rotor_viscous_friction_nms.png', 'vs_stator_tilt_deg.png']


def test_start_clear_runs_what_starts_inside_the_rotor(tmp_path, cluster):
    body = {**SPEC, 'start': 'clear', 'grid': {'stator.tilt_deg': {'values': [3.0]}},
            'random': {}}
    path = tmp_path / 'clear.yaml'
    path.write_text(yaml.safe_dump(body))
    row, = rs.read_rows(run_study(load_spec(path), tmp_path / 'c.csv', scheduler=cluster,
                                  progress=False).out)
    assert not row['failed'] and row['deepest_penetration_m'] < 1e-6
    from ipmc_motor_ros.model.motor import load_motor_config
    own = math.degrees(load_motor_config('paper_stepping').rotor_dynamics.initial_angle_rad)
    assert row['initial_angle_deg'] != pytest.approx(own)      # moved to a clear start


def _poisoned(spec, docs, points, cache_dir=None):
    """``evaluate_all``, except that a task holding point 4 dies (as a killed worker's)."""
    from ipmc_motor_ros.studies.point import evaluate_all
    if any(p.index == 4 for p in points):
        raise RuntimeError('the worker died')
    return evaluate_all(spec, docs, points, cache_dir)


def test_a_task_that_fails_is_split_and_only_its_bad_point_fails(tmp_path, monkeypatch):
    from distributed import LocalCluster

    from ipmc_motor_ros.studies import engine
    # 12 points of 1 s on one worker: tasks of 6, 3, 2 and 1 points (half the work left)
    body = {'name': 'split', 'model_config': 'paper_stepping', 'duration_s': 1.0,
            'grid': {'drive.period_s': {'start': 7.0, 'stop': 18.0, 'count': 12}}}
    path = tmp_path / 'split.yaml'
    path.write_text(yaml.safe_dump(body))
    spec = load_spec(path)
    study = engine.prepare(spec)
    assert [len(g) for g in engine.tasks(study.points, study.steps, 1)] == [6, 3, 2, 1]
    monkeypatch.setattr(engine, 'evaluate_all', _poisoned)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        run = run_study(spec, tmp_path / 'split.csv', scheduler=cluster.scheduler_address,
                        progress=False)
    rows = rs.read_rows(run.out)
    assert [r['index'] for r in rows] == list(range(12)) and run.failed == 1
    assert [r['index'] for r in rows if r['failed']] == [4]
    assert rows[4]['error'] == 'RuntimeError: the worker died'
    assert all(r['stages_made'] >= 0 for r in rows if not r['failed'])


def test_a_killed_sweep_resumes_from_its_journal(tmp_path, cluster):
    """The CLI as a user runs it, SIGKILLed mid-study, then --resume: every point, once."""
    import os
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    body = {**SPEC, 'duration_s': 4.0, 'random': {},
            'grid': {'stator.tilt_deg': {'values': [6.0, 6.5]},
                     'drive.period_s': {'start': 8.0, 'stop': 16.0, 'count': 6}}}
    path = tmp_path / 'killed.yaml'
    path.write_text(yaml.safe_dump(body))
    out = tmp_path / 'killed.parquet'
    root = Path(__file__).resolve().parents[2]
    env = {**os.environ, 'PYTHONPATH': str(root)}
    cmd = [sys.executable, '-m', 'ipmc_motor_ros.cli', 'sweep', str(path), '--out', str(out),
           '--workers', '1', '--no-progress']
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    journal = rs.journal_path(out)
    deadline = time.monotonic() + 120.0
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.exists() and journal.read_text().count('\n') >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, 'the study ended before it could be killed'
    finally:
        os.killpg(proc.pid, signal.SIGKILL)          # the client, its cluster, its workers
        proc.wait(30)
    done = journal.read_text().count('\n')
    assert 2 <= done < 12 and not out.exists()
    run = run_study(load_spec(path), out, scheduler=cluster, progress=False, resume=True)
    assert run.skipped == done and run.run == 12 - done and run.failed == 0
    assert [r['index'] for r in rs.read_rows(out)] == list(range(12))
