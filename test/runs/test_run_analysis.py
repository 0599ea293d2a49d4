"""Run summary and plots from a synthetic sim bag with known values."""

from __future__ import annotations

import math

import pytest
from ros_fixtures import motor_run, run_cli

from ipmc_motor_ros.bag import BagWriter
from ipmc_motor_ros.runs.analysis import load_run, summarize, summarize_bag

pytestmark = pytest.mark.usefixtures('ament_env')

V, I_A, SECONDS, STEPS = 2.0, 0.5, 2.0, 3


@pytest.fixture
def run_bag(tmp_path):
    with BagWriter(tmp_path / 'run') as w:
        ticks = motor_run(w, seconds=SECONDS, volts=V, amps=I_A, steps=STEPS)
    assert ticks == 201
    return tmp_path / 'run'


def test_summary_of_known_run(run_bag):
    s = summarize_bag(run_bag)
    assert s.time_source == 'header stamps'
    # sim time from the stamps (2 s), not log time (recorded at 1/3 real time: 6 s)
    assert s.duration_s == pytest.approx(SECONDS, abs=1e-9)
    assert s.steps == STEPS
    assert s.rotor_advance_rad == pytest.approx(STEPS * math.pi / 2)
    assert s.mean_speed_rad_s == pytest.approx(STEPS * math.pi / 2 / SECONDS)
    assert s.mean_speed_rpm == pytest.approx(s.mean_speed_rad_s * 60 / (2 * math.pi))
    assert list(s.peak_current_a) == ['ipmc_1', 'ipmc_2', 'ipmc_3', 'ipmc_4']
    assert all(v == pytest.approx(I_A) for v in s.peak_current_a.values())
    assert all(v == pytest.approx(I_A) for v in s.rms_current_a.values())
    # constant V and I on 4 actuators: E = 4 V I T exactly
    assert s.energy_j == pytest.approx(4 * V * I_A * SECONDS, rel=1e-12)
    assert s.messages == 5 * 201
    text = '\n'.join(s.lines())
    assert 'steps made:        3' in text and 'electrical energy: 8.0000 J' in text


def test_series_are_aligned_to_sim_time(run_bag):
    data = load_run(run_bag)
    for series in (data.voltages, data.currents, data.curvatures, data.contact_forces,
                   data.rotor_angle):
        assert len(series.t) == 201
        assert series.t[0] == 0.0 and series.t[-1] == pytest.approx(SECONDS)
    assert data.contact_forces.values[0].tolist() == pytest.approx([0.01, 0.02, 0.03, 0.04])
    assert data.curvatures.values[-1].tolist() == pytest.approx([0.5, 1.0, 1.5, 2.0])
    assert data.actuator_names == ['ipmc_1', 'ipmc_2', 'ipmc_3', 'ipmc_4']


def test_energy_of_a_ramp():
    """Integral of V*I for I = a t, V constant: V a T^2 / 2 (trapezoid is exact for lines)."""
    import numpy as np

    from ipmc_motor_ros.runs.analysis import RunData, Series
    t = np.linspace(0.0, 4.0, 81)
    data = RunData(voltages=Series(t, np.full((81, 1), 3.0), ['a']),
                   currents=Series(t, (0.25 * t)[:, None], ['a']))
    s = summarize(data)
    assert s.energy_j == pytest.approx(3.0 * 0.25 * 16 / 2)
    assert s.peak_current_a == {'a': pytest.approx(1.0)}
    assert s.steps == 0 and s.duration_s == pytest.approx(4.0)


def test_plot_cli_writes_pngs_and_prints_summary(run_bag, tmp_path):
    out = tmp_path / 'figs'
    result = run_cli('plot', str(run_bag), '--out', str(out))
    assert result.returncode == 0, result.stderr
    assert 'steps made:        3' in result.stdout
    pngs = sorted(p.name for p in out.glob('*.png'))
    assert pngs == ['contact_forces_currents.png', 'curvatures.png', 'motor_run.png',
                    'phase_voltages.png', 'rotor_angle.png']
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
