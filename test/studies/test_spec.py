"""Study specs: parsing, expansion, and the errors a bad spec gives before anything runs."""

import pytest
import yaml

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.studies import spec as sp
from ipmc_motor_ros.studies.engine import prepare
from ipmc_motor_ros.studies.point import base_documents, base_values, point_config


def write(tmp_path, **body):
    data = {'name': 't', 'model_config': 'paper_stepping', 'duration_s': 2.0, **body}
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_grid_random_and_their_order(tmp_path):
    s = sp.load_spec(write(tmp_path, seed=3, samples=2,
                           grid={'stator.tilt_deg': {'start': 5.0, 'stop': 6.0, 'count': 3},
                                 'drive.period_s': {'values': [10.0, 12.5]}},
                           random={'drive.amplitude_v': {'uniform': {'low': 0.9,
                                                                     'high': 1.1}}}))
    pts = sp.expand(s)
    assert len(pts) == 3 * 2 * 2 and [p.index for p in pts] == list(range(12))
    assert [p.as_dict()['stator.tilt_deg'] for p in pts[::4]] == [5.0, 5.5, 6.0]
    # every point its own stream: the same draws whatever the order they are made in
    again = sp.expand(s)
    assert [p.values for p in again] == [p.values for p in pts]
    draws = [p.as_dict()['drive.amplitude_v'] for p in pts]
    assert len(set(draws)) == 12 and all(0.9 <= d <= 1.1 for d in draws)
    other = sp.expand(sp.StudySpec(**{**s.__dict__, 'seed': 4}))
    assert [p.as_dict()['drive.amplitude_v'] for p in other] != draws


def test_scatter_is_about_the_base_value_and_reaches_the_model(tmp_path):
    s = sp.load_spec(write(tmp_path, samples=200, random={
        'actuator.constants.youngs_modulus_pa': {'scatter': {'relative_std': 0.01}}}))
    docs = base_documents(s)
    base = base_values(s, docs)['actuator.constants.youngs_modulus_pa']
    pts = sp.expand(s, base_values(s, docs))
    ye = [p.as_dict()['actuator.constants.youngs_modulus_pa'] for p in pts]
    mean = sum(ye) / len(ye)
    assert abs(mean / base - 1.0) < 0.003
    sd = (sum((y - mean) ** 2 for y in ye) / len(ye)) ** 0.5
    assert 0.008 < sd / base < 0.012
    cfg = point_config(docs, pts[0])
    # the drawn modulus is the actuator's and, through it, the strip material's
    assert cfg.actuator.constants.youngs_modulus_pa == ye[0]
    assert cfg.mechanics.material.youngs_modulus_pa == ye[0]


def test_a_list_parameter_sets_every_entry(tmp_path):
    s = sp.load_spec(write(tmp_path, grid={'stator.tilt_deg': {'values': [5.5]}}))
    study = prepare(s)
    docs, points = study.docs, study.points
    cfg = point_config(docs, points[0])
    assert len(set(cfg.stator.tilt_rad)) == 1 and cfg.stator.tilt_rad[0] == pytest.approx(
        0.0959931, rel=1e-6)


@pytest.mark.parametrize('body, words', [
    ({'grid': {'stator.tilt': {'values': [5.0]}}}, "unknown parameter path 'stator.tilt'"),
    ({'grid': {'actuator.constants.youngs': {'values': [1.0]}}}, 'unknown parameter path'),
    ({'grid': {'drive.period_s': {'values': []}}}, 'an empty range'),
    ({'grid': {'drive.period_s': {'start': 5.0, 'stop': 5.0, 'count': 3}}}, 'an empty range'),
    ({'random': {'drive.period_s': {'uniform': {'low': 2.0, 'high': 1.0}}}}, 'an empty range'),
    ({'grid': {'drive.amplitude_v': {'values': [1.0, 3.0]}}},
     'point 1 (drive.amplitude_v = 3): the model refuses it'),
    ({'grid': {'rotor.n_teeth': {'values': [0]}}}, 'the model refuses it'),
    ({'grid': {'name': {'values': [1.0]}}}, 'is not a number'),
    ({}, 'no parameter to vary'),
    ({'grid': {'drive.period_s': {'values': [12.5]}}, 'samples': 3}, 'draws of nothing'),
])
def test_bad_specs_are_one_line_before_anything_runs(tmp_path, body, words, capsys):
    out = tmp_path / 'results.csv'
    rc = main(['sweep', str(write(tmp_path, **body)), '--out', str(out), '--no-progress'])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert words in err[0], err[0]
    assert not out.exists()                      # nothing ran, nothing written


def test_a_spec_file_that_is_not_yaml(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('grid: [unclosed\n')
    assert main(['sweep', str(bad)]) == 2
    assert 'bad.yaml' in capsys.readouterr().err


def test_points_are_grouped_into_tasks_of_about_task_steps():
    from ipmc_motor_ros.studies.engine import TASK_STEPS, tasks
    from ipmc_motor_ros.studies.spec import Point
    pts = [Point(i, (('x', float(i)),)) for i in range(10)]
    # 10 points of 10,000 steps on 1 worker: 4 points (TASK_STEPS) first, then at most half
    # the work left: 3 of the 6 left, 2 of 3, the last alone; in order, none lost
    assert TASK_STEPS == 40_000
    groups = tasks(pts, [10_000] * 10, workers=1)
    assert [[p.index for p in g] for g in groups] == [[0, 1, 2, 3], [4, 5, 6], [7, 8], [9]]
    # a long study on 2 workers: TASK_STEPS decides until the last quarter of the work
    many = [Point(i, ()) for i in range(1000)]
    sizes = [len(g) for g in tasks(many, [10_000] * 1000, workers=2)]
    assert sum(sizes) == 1000 and sizes[:240] == [4] * 240 and sizes[-4:] == [1] * 4
    assert sizes == sorted(sizes, reverse=True)
    # a point longer than the aim closes its task; tiny studies: a task a point
    sizes = [len(g) for g in tasks(many[:9], [10_000] * 4 + [90_000] + [10_000] * 4, 1)]
    assert sizes == [4, 1, 2, 1, 1]
    assert [[p.index for p in g] for g in tasks(pts[:2], [5, 5], workers=8)] == [[0], [1]]
