"""The ipmc-motor command line: actuator, motor and characterize runs, and bad arguments."""

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.cli.actuator import CSV_COLUMNS
from ipmc_motor_ros.cli.motor import motor_csv_header


def cli(argv, capsys):
    """Run ``ipmc-motor argv`` in this process; return (exit status, stderr)."""
    try:
        rc = main(argv)
    except SystemExit as exc:           # argparse's own errors
        rc = exc.code
    return rc, capsys.readouterr().err


def test_entry_point_smoke():
    # one real process through the console entry: status 2, argparse's usage and one error
    # line, no traceback (the other bad-argument tests call main() in this process)
    proc = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.cli', 'actuator',
                           '--duration', '-1'], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and 'Traceback' not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (
        "ipmc-motor actuator: error: argument --duration: '-1' is outside (0, 3600]")


def read_csv(path):
    with open(path, newline='') as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


def test_actuator_run_writes_csv_and_plot(tmp_path, capsys):
    csv_path, png = tmp_path / 'out' / 'a.csv', tmp_path / 'a.png'
    rc = main(['actuator', '--waveform', 'square', '--amplitude', '1.25', '--period', '15',
               '--duration', '20', '--csv', str(csv_path), '--plot', str(png)])
    assert rc == 0
    out = capsys.readouterr().out
    assert 'peak |current|' in out and 'steady polymer potential V_ss' in out
    header, data = read_csv(csv_path)
    assert tuple(header) == CSV_COLUMNS == (
        'time_s', 'input_voltage_v', 'polymer_voltage_v', 'current_a', 'curvature_1pm',
        'tip_deflection_m')
    assert data.shape == (20000, 6)
    np.testing.assert_allclose(data[:, 0], 1e-3 * np.arange(1, 20001))
    i = data[:, 3]
    # the polarity reversal at 7.5 s gives about twice the step-from-rest current
    assert i[7500] < -0.06 and 0.03 < i[0] < 0.036
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b'\x89PNG'


# Paper Table 1: Ra + Rc in ohm and the leakage coefficients of eq (2), Y1..Y3
R_OHM = 15.0 + 20.0
Y_COEF = (0.02e-3, 0.1e-3, 0.5e-3)


def steady_polymer_voltage(u):
    """Eq (1) at rest for a DC input u > 0: (u - V)/R = Y1 V + Y2 V^2 + Y3 V^3."""
    y1, y2, y3 = Y_COEF
    roots = np.roots([y3, y2, y1 + 1.0 / R_OHM, -u / R_OHM])
    real = roots[np.abs(roots.imag) < 1e-12].real
    (v,) = real[(real > 0) & (real < u)]
    return float(v)


def test_actuator_step_settles_to_the_dc_operating_point(tmp_path, capsys):
    csv_path = tmp_path / 's.csv'
    u0 = 1.25
    rc = main(['actuator', '--waveform', 'step', '--amplitude', str(u0), '--duration', '20',
               '--csv', str(csv_path)])
    assert rc == 0
    assert 'steady polymer potential V_ss' in capsys.readouterr().out
    header, data = read_csv(csv_path)
    assert tuple(header) == CSV_COLUMNS
    assert data.shape == (20000, 6)
    t, u, v, i, k, d = data.T
    np.testing.assert_allclose(t, 1e-3 * np.arange(1, 20001))
    np.testing.assert_array_equal(u, u0)
    # from rest the polymer is uncharged: the first current is U/R (Table 3's I_s0)...
    assert 0.99 * u0 / R_OHM < i[0] <= u0 / R_OHM
    # ... and it only decays as the polymer charges (one state, V, rising monotonically)
    assert np.all(np.diff(i) <= 1e-15) and np.all(np.diff(v) >= -1e-15)
    # settled: over the last 5 s nothing moves, at the DC operating point of eq (1)
    last = t >= 15.0
    for col in (v, i, k, d):
        assert np.ptp(col[last]) <= 1e-9 * max(np.max(np.abs(col)), 1e-12)
    v_ss = steady_polymer_voltage(u0)
    assert v[-1] == pytest.approx(v_ss, rel=1e-6)
    assert i[-1] == pytest.approx((u0 - v_ss) / R_OHM, rel=1e-5)
    y1, y2, y3 = Y_COEF
    assert i[-1] == pytest.approx(y1 * v_ss + y2 * v_ss ** 2 + y3 * v_ss ** 3, rel=1e-5)
    # the steady values for sample 1 at 1.25 V of the hand analysis (docs/model.md)
    assert k[-1] == pytest.approx(9.4, rel=0.02)
    assert d[-1] == pytest.approx(6.3e-3, rel=0.03)


def test_actuator_sine_is_periodic_odd_symmetric_and_capacitive(tmp_path):
    csv_path = tmp_path / 'sine.csv'
    u0, period = 1.25, 10.0
    rc = main(['actuator', '--waveform', 'sine', '--amplitude', str(u0), '--period',
               str(period), '--duration', '40', '--csv', str(csv_path)])
    assert rc == 0
    header, data = read_csv(csv_path)
    assert tuple(header) == CSV_COLUMNS
    assert data.shape == (40000, 6)
    t, u, v, i, k, d = data.T
    np.testing.assert_allclose(t, 1e-3 * np.arange(1, 40001))
    # the input is U sin(2 pi t / T), held over each 1 ms step from its midpoint value
    np.testing.assert_allclose(u, u0 * np.sin(2 * np.pi * (t - 0.5e-3) / period), atol=1e-12)
    n = int(round(period / 1e-3))
    h = n // 2
    last, prev = slice(-n, None), slice(-2 * n, -n)
    for col in (v, i, k, d):
        scale = np.max(np.abs(col[last]))
        assert scale > 0
        # periodic once the start-up transient has gone (the last two periods agree)
        np.testing.assert_allclose(col[last], col[prev], atol=1e-6 * scale)
        # the model is odd in U and the input is half-wave odd, u(t + T/2) = -u(t),
        # so every response is too
        np.testing.assert_allclose(col[-n - h:-h] + col[last], 0.0, atol=1e-6 * scale)
    # the polymer is a (leaky) capacitor behind R: over the last period the current's
    # fundamental leads the input by between 0 and 90 deg, and V is smaller than U
    ph = 2 * np.pi * (t[last] - 0.5e-3) / period
    lead = np.angle(np.sum(i[last] * np.exp(-1j * ph)) / np.sum(u[last] * np.exp(-1j * ph)))
    assert 0.0 < np.degrees(lead) < 90.0
    assert np.max(np.abs(v[last])) < u0
    # a lead below 90 deg: at the input's peak the polymer is still charging (i > 0)
    assert i[last][np.argmax(u[last])] > 0.0


@pytest.mark.parametrize('kind', ['parent_is_a_file', 'proc'])
def test_actuator_unwritable_plot_path_exits_2_with_one_line(tmp_path, kind, capsys):
    # (a read-only directory is no test here: CI runs as root, which writes there anyway)
    if kind == 'parent_is_a_file':
        (tmp_path / 'afile').write_text('x')
        png = tmp_path / 'afile' / 'a.png'
    else:
        png = Path('/proc/ipmc_motor_ros_test.png')    # exists, refuses new files
    rc, err = cli(['actuator', '--waveform', 'step', '--duration', '1', '--plot', str(png)],
                  capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith('ipmc-motor actuator: error: ')
    assert str(png) in lines[0]
    assert not png.exists()


@pytest.mark.parametrize('args, words', [
    (['--duration', '-1'], "'-1' is outside (0, 3600]"),
    (['--duration', '1e12'], 'is outside (0, 3600]'),
    (['--amplitude', '300'], 'is outside [-10, 10]'),
    (['--waveform', 'triangle'], 'invalid choice'),
    (['--amplitude', 'nan'], "'nan' is outside [-10, 10]"),
    (['--config', '/tmp'], 'is a directory, not a YAML file'),
    (['--csv', '/proc/nope/x.csv'], 'cannot create the directory'),
    (['--sample', '9'], 'unknown sample 9'),
    (['--config', '/nonexistent/act.yaml'], 'config file not found'),
])
def test_actuator_bad_arguments_exit_2_with_one_message(args, words, capsys):
    rc, err = cli(['actuator', *args], capsys)
    assert rc == 2 and words in err


def test_motor_run_csv_columns_and_plot(tmp_path, capsys):
    csv_path, png = tmp_path / 'm.csv', tmp_path / 'm.png'
    rc = main(['motor', '--config', 'paper_stepping', '--duration', '12.5', '--csv',
               str(csv_path), '--plot', str(png), '--cache-dir', str(tmp_path / 'cache')])
    assert rc == 0
    out = capsys.readouterr().out
    assert 'rotor angle' in out
    deepest = [line for line in out.splitlines() if line.startswith('deepest penetration')]
    assert len(deepest) == 1 and float(deepest[0].split()[2]) < 1.0          # um
    assert 'peak compression' in out and 'Euler load' in out and 'would buckle' not in out
    header, data = read_csv(csv_path)
    assert header == motor_csv_header(4)
    assert header[:6] == ['time_s', 'rotor_angle_rad', 'rotor_speed_radps', 'rotor_torque_nm',
                          'voltage_1_v', 'current_1_a']
    assert header[-1] == 'contact_force_4_n' and len(header) == 4 + 5 * 4
    assert data.shape == (12500, 24)
    assert np.degrees(data[-1, 1]) == pytest.approx(180.0, abs=5.0)    # two 90 deg stages
    assert png.read_bytes()[:4] == b'\x89PNG'


def test_motor_reports_buckling_stretch_and_strain(tmp_path, capsys):
    # paper_literal's jam presses a tip end-on beyond the clamped-free Euler load: the
    # summary says so, and gives the largest stretch, the electrodes' strain and the
    # largest turn of a strip's tangent (far below the 180 deg of a possible self-contact)
    rc = main(['motor', '--config', 'paper_literal', '--duration', '25',
               '--cache-dir', str(tmp_path / 'cache')])
    assert rc == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith('peak compression'))
    assert float(line.split('(')[1].split()[0]) > 1.0                    # x the Euler load
    assert 'it buckles unless its tip is held' in line
    turn = next(x for x in out.splitlines() if x.startswith('largest turn'))
    assert 0.0 < float(turn.split()[2]) < 180.0 and 'may touch itself' not in out
    stretch = next(x for x in out.splitlines() if x.startswith('largest stretch'))
    assert 0.0 < float(stretch.split()[2]) < 10.0                        # um
    strain = next(x for x in out.splitlines() if x.startswith('surface strain'))
    assert 0.0 < float(strain.split()[2]) < float(strain.split('up to ')[1].split()[0])


def test_motor_with_faults_at_their_times(tmp_path, capsys):
    csv_path = tmp_path / 'f.csv'
    rc = main(['motor', '--duration', '3', '--fault', '1:open@1', '--fault', 'encoder:dropout@2',
               '--fault', 'command:delay=0.5', '--csv', str(csv_path),
               '--cache-dir', str(tmp_path / 'cache')])
    assert rc == 0
    out = capsys.readouterr().out
    assert 'fault             from 1 s: actuator 1 open_circuit = True' in out
    header, data = read_csv(csv_path)
    assert header == motor_csv_header(4) + ['encoder_angle_rad']
    t = data[:, 0]
    volt1, cur1, enc = data[:, 4], data[:, 5], data[:, -1]
    assert np.all(volt1[t <= 0.5] == 0.0) and np.any(volt1[t > 0.6] != 0.0)   # 0.5 s late
    assert np.any(cur1[t < 1.0] != 0.0) and np.all(cur1[t > 1.0005] == 0.0)   # open at 1 s
    assert np.all(np.isfinite(enc[t < 2.0])) and np.all(np.isnan(enc[t > 2.0005]))


@pytest.mark.parametrize('args, words', [
    (['--config', 'no_such_motor'], 'unknown motor config'),
    (['--fault', '7:open'], "fault '7:open': actuator 7 is not in the motor (1-4)"),
    (['--fault', '1:short=maybe'], 'short is on or off'),
    (['--duration', '0'], "'0' is outside (0, 1000]"),
    (['--load-torque', 'inf'], "'inf' is outside [-1, 1]"),
    (['--load-torque', '1e300'], 'is outside [-1, 1]'),
])
def test_motor_bad_arguments(args, words, capsys):
    rc, err = cli(['motor', *args], capsys)
    assert rc == 2 and words in err


@pytest.mark.slow
@pytest.mark.slow        # 11 motor runs on a local Dask cluster (the characterize study)
def test_characterize_writes_curves(tmp_path, capsys):
    out = tmp_path / 'char'
    # 11 loads to 1e-7 N m: a 1e-8 N m resolution (the shipped 41 to 2e-7: docs/studies.md)
    rc = main(['characterize', '--periods', '20', '--loads', '11', '--max-load', '1e-7',
               '--out', str(out), '--workers', '2', '--cache-dir', str(tmp_path / 'cache')])
    assert rc == 0
    header, speed = read_csv(out / 'speed_vs_period.csv')
    assert header == ['period_s', 'step_rate_hz', 'mean_speed_radps', 'full_steps']
    # full steps at 20 s: speed = pi / Ts (where steps are lost, the step rate's limit:
    # test_motor.py)
    assert list(speed[:, 3]) == [1.0]
    np.testing.assert_allclose(speed[:, 2] * speed[:, 0], np.pi, rtol=0.03)
    header, pull = read_csv(out / 'pull_out.csv')
    assert header == ['period_s', 'step_rate_hz', 'pull_out_torque_nm']
    # 20 s carries a few 1e-8 N m (the curve peaks near Ts = 16 s, docs/model.md), on the
    # grid asked for
    assert pull.shape[0] == 1 and 1e-8 < pull[0, 2] < 1e-7
    assert pull[0, 2] / 1e-8 == pytest.approx(round(pull[0, 2] / 1e-8), abs=1e-6)
    import pandas as pd
    loads = pd.read_parquet(out / 'results.parquet')['rotor.load_torque_nm']
    np.testing.assert_allclose(np.sort(loads.to_numpy()), np.linspace(0.0, 1e-7, 11))
    assert (out / 'characterization.png').stat().st_size > 10000
    capsys.readouterr()
    rc, err = cli(['characterize', '--periods', '1,x'], capsys)
    assert rc == 2 and 'comma-separated numbers' in err
