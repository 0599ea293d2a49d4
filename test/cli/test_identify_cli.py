"""``ipmc-motor identify``: CSV and bag in, a fitted actuator YAML out, used as a model."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import yaml
from ros_fixtures import FA, T0, cdr, multi_array

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model import identify as idf


def ok_columns(n=100):
    t = 0.01 * np.arange(1, n + 1)
    return {'time_s': t, 'input_voltage_v': np.ones(n), 'current_a': np.ones(n) * 1e-3}


def cli(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.slow                       # (two runs, a fit and a plot)
def test_csvs_from_the_actuator_command_fit_back_to_table_1(tmp_path, capsys):
    # the actuator command's own CSV (Table 1, no noise): the fit returns Table 1, and its
    # output loads as an actuator config and as a model config
    for kind, amp in (('square', 1.25), ('sine', 2.0)):
        rc, _, err = cli(['actuator', '--waveform', kind, '--amplitude', str(amp),
                          '--period', '12', '--duration', '24', '--time-step', '0.002',
                          '--csv', str(tmp_path / f'{kind}.csv')], capsys)
        assert rc == 0, err
    out = tmp_path / 'fitted.yaml'
    rc, text, err = cli(['identify', str(tmp_path / 'square.csv'), '--validate',
                         str(tmp_path / 'sine.csv'), '--out', str(out), '--plot',
                         str(tmp_path / 'fit.png')], capsys)
    assert rc == 0, err
    assert 'held dielectric_permittivity_f_per_m' in text and 'held-out sine.csv' in text
    assert (tmp_path / 'fit.png').stat().st_size > 10_000
    table1 = act.load_actuator_params()
    fitted = act.load_actuator_params(out)
    for name in ('resistance_ohm', 'anion_concentration_mol_per_m3', 'youngs_modulus_pa',
                 'mechanical_time_constant_s'):
        assert idf.start_value(fitted, name) == pytest.approx(
            idf.start_value(table1, name), rel=0.01), name
    from ipmc_motor_ros.model.motor import load_motor_config
    cfg = load_motor_config(str(out))                  # wherever a model config goes
    assert cfg.name == 'paper_stepping+fitted' and cfg.actuator.constants == fitted.constants
    assert yaml.safe_load(out.read_text())['default_sample'] == 1


def write_actuator_bag(path, params, seconds=20.0, rate=100.0, n=2, drop_currents=(),
                       current_lag_ns=0):
    from ipmc_motor_ros.bag import BagWriter
    from ipmc_motor_ros.model.waveforms import sample_waveform
    steps = int(seconds * rate)
    u = sample_waveform('square', 1.25, 10.0, steps, 1.0 / rate)
    u = np.stack([u, -u], axis=1)[:, :n]
    tr = act.ActuatorSimulator(params, n).run(u, 1.0 / rate)
    with BagWriter(path) as w:
        ids = {k: w.add_topic(f'/motor/actuator_{k}', FA)
               for k in ('voltages', 'currents', 'curvatures')}
        for i in range(steps):
            t = T0 + int(round(tr['time_s'][i] * 1e9))
            for k, key in (('voltages', 'input_voltage_v'), ('currents', 'current_a'),
                           ('curvatures', 'curvature_1pm')):
                if k == 'currents' and i in drop_currents:
                    continue                          # lost on the way to the recorder
                tk = t + (current_lag_ns if k == 'currents' else 0)
                w.write(ids[k], cdr(multi_array(list(tr[key][i])), FA), tk, tk)


@pytest.mark.usefixtures('ament_env')
def test_a_bag_of_the_actuator_topics_fits_every_actuator(tmp_path, capsys):
    truth = idf._with(act.load_actuator_params(), {'resistance_ohm': 40.0})
    write_actuator_bag(tmp_path / 'bag', truth)
    from ipmc_motor_ros.runs.series import actuator_measurements
    series = actuator_measurements(tmp_path / 'bag')
    assert [m.name for m in series] == ['bag/motor[0]', 'bag/motor[1]']
    out = tmp_path / 'fitted.yaml'
    rc, text, err = cli(['identify', str(tmp_path / 'bag'), '--out', str(out),
                         '--free', 'resistance_ohm,mechanical_time_constant_s'], capsys)
    assert rc == 0, err
    fitted = act.load_actuator_params(out)
    assert fitted.resistance_ohm == pytest.approx(40.0, rel=0.01)
    rc, _, err = cli(['identify', str(tmp_path / 'bag'), '--actuator', '5', '--out',
                      str(out)], capsys)
    assert rc == 2 and 'actuator 5 is not in the bag (2 actuators: 0-1)' in err


@pytest.mark.usefixtures('ament_env')
def test_a_bag_with_lost_and_late_messages_pairs_samples_by_time(tmp_path):
    # currents logged 3 ms after the voltages, and three of them lost: every sample kept
    # pairs a voltage with the current of its own tick (by index they would shift)
    truth = idf._with(act.load_actuator_params(), {'resistance_ohm': 40.0})
    write_actuator_bag(tmp_path / 'bag', truth, n=1, drop_currents=(100, 101, 700),
                       current_lag_ns=3_000_000)
    from ipmc_motor_ros.runs.series import actuator_measurements
    (m,) = actuator_measurements(tmp_path / 'bag')
    assert m.time_s.size == 2000 - 3
    # the bag's own series (write_actuator_bag's run), sample by sample
    from ipmc_motor_ros.model.waveforms import sample_waveform
    u = sample_waveform('square', 1.25, 10.0, 2000, 0.01)[:, None]
    tr = act.ActuatorSimulator(truth, 1).run(u, 0.01)
    k = np.rint((m.time_s - T0 * 1e-9) / 0.01).astype(int) - 1      # each sample's tick
    assert sorted(set(range(2000)) - set(k)) == [100, 101, 700]
    assert np.array_equal(m.current_a, tr['current_a'][k, 0])       # its own tick's current
    assert np.array_equal(m.input_voltage_v, u[k, 0])


def test_fixing_one_parameter_keeps_kappa_e_held(tmp_path, monkeypatch, capsys):
    seen = {}

    def fake(data, start, free=None, fixed=None):
        seen['free'] = free
        raise idf.DataError('stop here')

    monkeypatch.setattr(idf, 'identify', fake)
    pd.DataFrame(ok_columns()).to_csv(tmp_path / 'ok.csv', index=False)
    rc, _, err = cli(['identify', str(tmp_path / 'ok.csv'), '--fix', 'youngs_modulus_pa',
                      '--out', str(tmp_path / 'f.yaml')], capsys)
    assert rc == 2 and 'stop here' in err
    assert 'youngs_modulus_pa' not in seen['free']
    assert 'dielectric_permittivity_f_per_m' not in seen['free']      # still held


@pytest.mark.usefixtures('ament_env')
@pytest.mark.parametrize('make, words', [
    ('bag without topics', 'no actuator_voltages and actuator_currents topics'),
    ('missing column', "missing column(s) ['current_a']"),
    ('no file', 'no such file'),
    ('bad fix', '--fix youngs: not a fittable parameter'),
    ('negative fix', 'resistance_ohm = -5: must be > 0'),
    ('free and fixed', 'resistance_ohm is in both --free and --fix'),
])
def test_bad_input_is_one_line(tmp_path, capsys, make, words):
    args = ['identify']
    if make == 'bag without topics':
        from bag_helpers import write_positions
        write_positions(tmp_path / 'bag', 100)
        args.append(str(tmp_path / 'bag'))
    elif make == 'missing column':
        (tmp_path / 'x.csv').write_text('time_s,input_voltage_v\n' + ''.join(
            f'{0.01 * i},1\n' for i in range(1, 80)))
        args.append(str(tmp_path / 'x.csv'))
    elif make == 'no file':
        args.append(str(tmp_path / 'none.csv'))
    elif make == 'bad fix':
        args += [str(tmp_path / 'none.csv'), '--fix', 'youngs']
    else:
        pd.DataFrame(ok_columns()).to_csv(tmp_path / 'ok.csv', index=False)
        args += [str(tmp_path / 'ok.csv'), '--fix', 'resistance_ohm=-5']
        if make == 'free and fixed':
            args[-1] = 'resistance_ohm=40'
            args += ['--free', 'resistance_ohm']
    rc, _, err = cli(args + ['--out', str(tmp_path / 'f.yaml')], capsys)
    assert rc == 2 and words in err, err
    assert len(err.strip().splitlines()) == 1 and 'Traceback' not in err
