"""The results table and the documents a remote worker needs; the figures' axes.

A study's record beside its table, a row cut short by a kill, a point built with no file.
"""

import json
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.studies import results as rs
from ipmc_motor_ros.studies.engine import identity, prepare
from ipmc_motor_ros.studies.point import point_config
from ipmc_motor_ros.studies.spec import StudyError, load_spec

COLUMNS = ['index', 'x', 'failed']
ID = {'name': 's', 'documents': 'abc', 'seed': 1}


def rows(n, start=0):
    return [{'index': i, 'x': 0.5 * i, 'failed': False} for i in range(start, start + n)]


@pytest.mark.parametrize('suffix', ['.parquet', '.csv'])
def test_a_row_cut_short_by_a_kill_is_dropped_and_the_rest_kept(tmp_path, suffix):
    out = tmp_path / f't{suffix}'
    table = rs.ResultsTable(out, COLUMNS, resume=False, identity=ID)
    for r in rows(3):
        table.add(r)
    table._fh.close()                                  # killed: never closed
    written = out if suffix == '.csv' else rs.journal_path(out)
    with written.open('a') as fh:                      # ... in the middle of a row
        fh.write('{"index": 3, "x"' if suffix == '.parquet' else '3,1.')
    table = rs.ResultsTable(out, COLUMNS, resume=True, identity=ID)
    assert [r['index'] for r in table.done] == [0, 1, 2]
    for r in rows(2, start=3):
        table.add(r)
    table.close()
    got = rs.read_rows(out)
    assert [r['index'] for r in got] == [0, 1, 2, 3, 4]
    assert [float(r['x']) for r in got] == [0.0, 0.5, 1.0, 1.5, 2.0]


def test_resume_refuses_a_table_of_another_study(tmp_path):
    out = tmp_path / 't.csv'
    table = rs.ResultsTable(out, COLUMNS, resume=False, identity=ID)
    table.add(rows(1)[0])
    table.close()
    assert json.loads(rs.identity_path(out).read_text()) == ID
    with pytest.raises(StudyError, match=r'another study\'s \(documents, seed differ\)'):
        rs.ResultsTable(out, COLUMNS, resume=True, identity={**ID, 'seed': 2,
                                                            'documents': 'xyz'})
    rs.identity_path(out).unlink()
    with pytest.raises(StudyError, match='no record of its study'):
        rs.ResultsTable(out, COLUMNS, resume=True, identity=ID)


def spec_file(tmp_path, **kw):
    body = {'name': 'r', 'model_config': 'paper_stepping', 'duration_s': 1.0,
            'grid': {'stator.tilt_deg': {'values': [6.0]}}, **kw}
    path = tmp_path / 'r.yaml'
    path.write_text(yaml.safe_dump(body))
    return path


def test_the_identity_changes_with_the_motor_and_the_run(tmp_path):
    a = load_spec(spec_file(tmp_path))
    ida = identity(a, prepare(a).docs)
    b = load_spec(spec_file(tmp_path, model_config='paper_literal'))
    assert identity(b, prepare(b).docs)['documents'] != ida['documents']
    c = load_spec(spec_file(tmp_path, duration_s=2.0))
    assert identity(c, prepare(c).docs) == {**ida, 'duration_s': 2.0}


def test_a_point_builds_from_the_documents_alone(tmp_path, monkeypatch):
    # as on a remote worker: no config file at the client's paths
    spec = load_spec(spec_file(tmp_path))
    study = prepare(spec)
    here = point_config(study.docs, study.points[0])
    docs = replace(study.docs, base_dir=Path('/nonexistent'))

    def no_files(path):
        raise AssertionError(f'a worker read {path}')
    for mod in ('actuator_params', 'mechanics', 'motor_config'):
        monkeypatch.setattr(f'ipmc_motor_ros.model.{mod}.load_yaml', no_files)
    assert point_config(docs, study.points[0]) == replace(here, source=here.source)


@pytest.mark.parametrize('model', ['nope', '/nonexistent/motor.yaml'])
def test_an_unknown_model_config_is_one_line(tmp_path, capsys, model):
    rc = main(['sweep', str(spec_file(tmp_path, model_config=model)), '--out',
               str(tmp_path / 'o.csv'), '--no-progress'])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and 'model_config' in err[0] and model in err[0], err
    assert not (tmp_path / 'o.csv').exists()


def test_plots_tell_grid_axes_from_random_draws():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    import pandas as pd

    from ipmc_motor_ros.studies.plot import drawn, figures
    rng = np.random.default_rng(3)
    n = 40
    frame = pd.DataFrame({
        'index': range(n), 'drive.amplitude_v': np.repeat([0.8, 1.0], n // 2),
        'actuator.constants.youngs_modulus_pa': rng.normal(1e8, 3e6, n),
        'stages_made': rng.integers(0, 4, n), 'mean_speed_radps': rng.random(n),
        'energy_per_stage_j': rng.random(n), 'failed': [False] * n})
    assert drawn(frame, ['drive.amplitude_v', 'actuator.constants.youngs_modulus_pa']) == \
        ['actuator.constants.youngs_modulus_pa']
    figs = figures(frame, plt)
    assert set(figs) == {'vs_drive_amplitude_v', 'vs_actuator_constants_youngs_modulus_pa',
                         'spread'}                       # no map over a drawn axis
    ax = figs['vs_drive_amplitude_v'].axes[0]
    assert ax.get_legend() is None                       # not a line per draw
    spread = figs['spread'].axes[0]
    assert [t.get_text() for t in spread.get_legend().get_texts()] == [
        'drive.amplitude_v = 0.8', 'drive.amplitude_v = 1']
    plt.close('all')
