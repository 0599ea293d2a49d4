"""The ipmc-motor command line: actuator, motor and characterize runs, and bad arguments."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from ipmc_motor_ros.cli import main
from ipmc_motor_ros.cli.actuator import CSV_COLUMNS
from ipmc_motor_ros.cli.motor import motor_csv_header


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
def test_actuator_bad_arguments_exit_2_with_one_message(args, words):
    proc = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.cli', 'actuator', *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert words in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_motor_run_csv_columns_and_plot(tmp_path, capsys):
    csv_path, png = tmp_path / 'm.csv', tmp_path / 'm.png'
    rc = main(['motor', '--config', 'paper_stepping', '--duration', '12.5', '--csv',
               str(csv_path), '--plot', str(png), '--cache-dir', str(tmp_path / 'cache')])
    assert rc == 0
    assert 'rotor angle' in capsys.readouterr().out
    header, data = read_csv(csv_path)
    assert header == motor_csv_header(4)
    assert header[:6] == ['time_s', 'rotor_angle_rad', 'rotor_speed_radps', 'rotor_torque_nm',
                          'voltage_1_v', 'current_1_a']
    assert header[-1] == 'contact_force_4_n' and len(header) == 4 + 5 * 4
    assert data.shape == (12500, 24)
    assert np.degrees(data[-1, 1]) == pytest.approx(180.0, abs=5.0)    # two 90 deg stages
    assert png.read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize('args, words', [
    (['--config', 'no_such_motor'], 'unknown motor config'),
    (['--duration', '0'], "'0' is outside (0, 1000]"),
    (['--load-torque', 'inf'], "'inf' is outside [-1, 1]"),
    (['--load-torque', '1e300'], 'is outside [-1, 1]'),
])
def test_motor_bad_arguments(args, words):
    proc = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.cli', 'motor', *args],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and words in proc.stderr and 'Traceback' not in proc.stderr


def test_characterize_writes_curves(tmp_path, capsys):
    out = tmp_path / 'char'
    rc = main(['characterize', '--periods', '8,12.5,20', '--out', str(out), '--cache-dir',
               str(tmp_path / 'cache')])
    assert rc == 0
    header, speed = read_csv(out / 'speed_vs_period.csv')
    assert header == ['period_s', 'step_rate_hz', 'mean_speed_radps', 'full_steps']
    # full steps at 12.5 and 20 s: speed = pi / Ts; lost steps at 8 s
    assert list(speed[:, 3]) == [0.0, 1.0, 1.0]
    np.testing.assert_allclose(speed[1:, 2] * speed[1:, 0], np.pi, rtol=0.03)
    header, pull = read_csv(out / 'pull_out.csv')
    assert header == ['period_s', 'step_rate_hz', 'pull_out_torque_nm']
    assert pull[0, 2] == 0.0 and pull[1, 2] > 0.0 and pull[2, 2] >= pull[1, 2]
    assert (out / 'characterization.png').stat().st_size > 10000
    proc = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.cli', 'characterize',
                           '--periods', '1,x'], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and 'comma-separated numbers' in proc.stderr
