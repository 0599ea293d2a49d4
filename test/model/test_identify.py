"""Identification (model/identify.py) against data simulated from known parameters.

The reference is the truth the data were made from: the fit must find it within its own
95 % intervals, and within 2 % where the data pin a parameter that tightly; what the data
cannot tell apart must be reported, and a fit must predict a waveform it never saw.
"""

from __future__ import annotations

import numpy as np
import pytest

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model import identify as idf
from ipmc_motor_ros.model.waveforms import sample_waveform

#: The strip the "rig" measures: Table 1 changed by 10-50 % where the data can see it.
TRUE_CHANGES = {'resistance_ohm': 42.0, 'leakage_y2_a_per_v2': 1.5e-4,
                'leakage_y3_a_per_v3': 4.0e-4, 'anion_concentration_mol_per_m3': 1300.0,
                'youngs_modulus_pa': 5.0e8, 'mechanical_time_constant_s': 0.9}


@pytest.fixture(scope='module')
def start():
    return act.load_actuator_params()


@pytest.fixture(scope='module')
def truth(start):
    return idf._with(start, TRUE_CHANGES)


def rig(params, kind, amplitude, period, seconds, seed, noise=0.01, dt=0.01,
        mechanical='curvature_1pm'):
    """Return a measured run: the model's response plus white noise of ``noise`` x its peak."""
    u = sample_waveform(kind, amplitude, period, int(round(seconds / dt)), dt)
    return idf.synthetic_measurement(params, f'{kind}-{amplitude:g}V', u, dt, seed, noise,
                                     mechanical)


#: The rig's runs: square waves at 1 V and 2 V, a 3 V sine (amplitude, period, seconds).
RUNS = (('square', 1.0, 15.0, 30.0), ('square', 2.0, 15.0, 30.0), ('sine', 3.0, 10.0, 30.0))


@pytest.fixture(scope='module')
def fitted(start, truth):
    data = [rig(truth, k, a, ts, dur, seed=i + 1) for i, (k, a, ts, dur) in enumerate(RUNS)]
    return idf.identify(data, start)


@pytest.mark.slow                       # (fits of 30 s runs)
def test_the_fit_finds_the_truth_within_its_intervals_and_2_percent(fitted, truth):
    free = [n for n, e in fitted.estimates.items() if e.free]
    pinned = {n for n in free if fitted.estimates[n].pinned}
    assert {'resistance_ohm', 'anion_concentration_mol_per_m3', 'youngs_modulus_pa',
            'mechanical_time_constant_s'} <= pinned, fitted.estimates
    for name in free:
        e, true = fitted.estimates[name], idf.start_value(truth, name)
        assert e.low <= true <= e.high, (name, e, true)
        if e.pinned:                    # within 2 %, as the interval says
            assert abs(e.value - true) <= idf.PINNED * true, (name, e.value, true)
    # the others are fitted, their intervals hold the truth, and the report says the data
    # do not identify them to 2 %
    assert set(fitted.loose) == set(free) - pinned
    text = '\n'.join(fitted.lines())
    for name in fitted.loose:
        assert f'not identified to 2 % by the data: {name}' in text, text
    # Y1's current (2e-5 A/V) is below the noise: held, the data said why
    assert not fitted.estimates['leakage_y1_a_per_v'].free
    why = fitted.held['leakage_y1_a_per_v']
    assert 'not told apart' in why or 'not identified by the data' in why, why


@pytest.mark.slow                       # (a fit of a 20 s run)
def test_a_parameter_the_data_barely_see_is_held_with_its_interval(start, truth):
    # at 0.2 V the cubic leakage Y3 V^3 is 1e-6 of the current: its interval is enormous
    data = [rig(truth, 'square', 0.2, 10.0, 20.0, seed=21)]
    result = idf.identify(data, start, free=['resistance_ohm', 'leakage_y3_a_per_v3',
                                             'anion_concentration_mol_per_m3'])
    assert not result.estimates['leakage_y3_a_per_v3'].free
    why = result.held['leakage_y3_a_per_v3']
    assert 'not identified by the data' in why and ('spans a factor' in why
                                                    or 'bound' in why), why
    assert result.estimates['resistance_ohm'].pinned


@pytest.mark.slow                       # (2 fits of two 20 s runs)
def test_the_intervals_hold_the_truth_as_often_as_they_say(start, truth):
    # over 2 noise draws, the 95 % intervals of every free parameter: a correct interval
    # misses about 1 in 20. A gross error of the intervals only: their coverage is measured
    # over 30 draws by benchmarks/identify_coverage.py
    inside = total = 0
    for seed in range(2):
        data = [rig(truth, 'square', 1.0, 10.0, 20.0, seed=50 + 2 * seed),
                rig(truth, 'sine', 3.0, 10.0, 20.0, seed=51 + 2 * seed)]
        result = idf.identify(data, start)
        for name, e in result.estimates.items():
            if e.free:
                total += 1
                inside += e.low <= idf.start_value(truth, name) <= e.high
    assert total >= 10
    assert total - inside <= 3, (inside, total)   # P(more than 3 of 12 miss) ~ 0.2 %


@pytest.mark.slow                       # (fits of 30 s runs)
def test_what_the_data_cannot_tell_apart_is_held_and_said(start, truth, fitted):
    # by default kappa_e is held: the current sees it and C- only as their product
    why = fitted.held['dielectric_permittivity_f_per_m']
    assert 'product' in why and not fitted.estimates['dielectric_permittivity_f_per_m'].free
    text = '\n'.join(fitted.lines())
    assert 'alpha0' in text and 'Ra + Rc' in text            # the structural holds
    assert 'G(s) lowers it by' in text
    assert fitted.mse_with_lag < fitted.mse_without_lag      # the lag is real here
    # freed by name, the fit finds the pair it cannot tell apart and holds one of them
    data = [rig(truth, 'square', 1.0, 15.0, 20.0, seed=9)]
    both = idf.identify(data, start, free=['resistance_ohm', 'anion_concentration_mol_per_m3',
                                           'dielectric_permittivity_f_per_m'])
    held = [n for n in ('anion_concentration_mol_per_m3', 'dielectric_permittivity_f_per_m')
            if not both.estimates[n].free]
    assert len(held) == 1 and 'correlation' in both.held[held[0]], both.held


@pytest.mark.slow                       # (fits of 30 s runs)
def test_without_a_mechanical_channel_ye_and_tm_are_not_identifiable(start, truth):
    data = [rig(truth, 'square', 1.25, 15.0, 20.0, seed=3, mechanical=None)]
    result = idf.identify(data, start)
    for name in idf.MECHANICAL:
        assert not result.estimates[name].free
        assert 'no curvature or tip deflection' in result.held[name]
    assert result.estimates['resistance_ohm'].value == pytest.approx(42.0, rel=0.02)


@pytest.mark.slow                       # (a fit of a 20 s run)
def test_a_fit_on_one_waveform_predicts_a_held_out_one(start, truth):
    train = rig(truth, 'square', 1.25, 15.0, 20.0, seed=4)
    held = rig(truth, 'sine', 2.0, 8.0, 16.0, seed=5)
    result = idf.identify([train], start)
    fit_err = idf.prediction_error(result.params, held)
    table1_err = idf.prediction_error(start, held)
    clean = idf.simulate(truth, held)                      # the noise-free truth
    for ch in ('current_a', 'curvature_1pm'):
        noise = float(np.sqrt(np.mean((getattr(held, ch) - clean[ch]) ** 2)))
        assert fit_err[ch] < 1.3 * noise, (ch, fit_err[ch], noise)   # down to the noise
        assert fit_err[ch] < 0.5 * table1_err[ch], (ch, fit_err[ch], table1_err[ch])


def test_fixed_and_requested_parameters_are_held(start, truth):
    data = [rig(truth, 'square', 1.25, 15.0, 20.0, seed=6)]
    result = idf.identify(data, start, free=['resistance_ohm', 'mechanical_time_constant_s'],
                          fixed={'youngs_modulus_pa': 5.0e8})
    assert result.free == ['resistance_ohm', 'mechanical_time_constant_s']
    assert result.estimates['youngs_modulus_pa'].value == 5.0e8
    assert 'fixed by request' in result.held['youngs_modulus_pa']
    assert 'held by request' in result.held['leakage_y1_a_per_v']
    with pytest.raises(idf.ConfigError, match='unknown parameter'):
        idf.identify(data, start, free=['youngs'])
    with pytest.raises(idf.ConfigError, match='resistance_ohm = -5: must be > 0'):
        idf.identify(data, start, fixed={'resistance_ohm': -5.0})
    with pytest.raises(idf.ConfigError, match='both free and fixed'):
        idf.identify(data, start, free=['resistance_ohm'], fixed={'resistance_ohm': 40.0})
    with pytest.raises(idf.ConfigError, match='mechanical_time_constant_s = 200'):
        idf.identify(data, start, fixed={'mechanical_time_constant_s': 200.0})
    # with Tm held, the report still weighs G(s) against none
    assert result.mse_with_lag is not None and result.mse_without_lag is not None


def ok_columns(n=100):
    t = 0.01 * np.arange(1, n + 1)
    return {'time_s': t, 'input_voltage_v': np.ones(n), 'current_a': np.ones(n) * 1e-3}


@pytest.mark.parametrize('change, words', [
    (lambda c: c.pop('current_a'), "missing column(s) ['current_a']"),
    (lambda c: c['current_a'].__setitem__(7, np.nan), 'current_a is not a finite number in row 8'),
    (lambda c: c['time_s'].__setitem__(10, c['time_s'][9]), 'time_s does not increase at row 11'),
    (lambda c: [c.__setitem__(k, v[:20]) for k, v in list(c.items())],
     '20 samples; a fit needs at least 50'),
    (lambda c: c['input_voltage_v'].__setitem__(3, 40.0), 'input_voltage_v reaches 40 V'),
])
def test_bad_data_is_one_clear_error(change, words):
    cols = ok_columns()
    change(cols)
    with pytest.raises(idf.DataError) as exc:
        idf.measurement('rig.csv', cols)
    assert words in str(exc.value) and '\n' not in str(exc.value)


def test_a_csv_round_trip_and_a_bad_csv(tmp_path):
    import pandas as pd
    cols = ok_columns()
    pd.DataFrame(cols).to_csv(tmp_path / 'ok.csv', index=False)
    m = idf.load_csv(tmp_path / 'ok.csv')
    assert m.time_s.size == 100 and m.mechanical is None
    (tmp_path / 'bad.csv').write_text('time_s,input_voltage_v\n0.1,1\n')
    with pytest.raises(idf.DataError, match="missing column"):
        idf.load_csv(tmp_path / 'bad.csv')
    with pytest.raises(idf.DataError, match='no such file'):
        idf.load_csv(tmp_path / 'none.csv')
