"""Actuator model (eqs 1-6, 8) against closed forms, a tight solve_ivp and the paper."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model.errors import SimulationError
from ipmc_motor_ros.model.waveforms import sample_waveform

P = act.load_actuator_params()
DT = 1e-3          # the shipped motors' physics step


def test_derived_constants_match_closed_forms():
    c = P.constants
    a = c.faraday_c_per_mol / (c.gas_constant_j_per_mol_k * c.temperature_k)
    b = c.faraday_c_per_mol ** 2 * c.anion_concentration_mol_per_m3 / (
        c.dielectric_permittivity_f_per_m * c.gas_constant_j_per_mol_k * c.temperature_k)
    assert P.a_per_v == pytest.approx(38.68, abs=0.01)
    assert P.b_per_m2 == pytest.approx(7.6e13, rel=0.01)
    assert P.a_per_v == pytest.approx(a) and P.b_per_m2 == pytest.approx(b)
    assert P.resistance_ohm == 35.0
    # C1(0) = W L kappa_e sqrt(b)/2 = 43 mF for sample 1 (docs/model.md)
    assert float(act.double_layer_capacitance_f(0.0, P)) == pytest.approx(0.0432, rel=2e-3)


def test_gamma_small_voltage_limit_and_typo_reading():
    v = np.array([1e-6, 1e-4, 1e-3])
    assert act.gamma_v2pm2(v, P) == pytest.approx(P.b_per_m2 * v ** 2 / 8, rel=2e-3)
    # eq (4) read as (b/a^2)(x - ln x - 1), x = aV/(e^{aV} - 1), evaluated directly
    for vi in (0.05, 0.5, 1.0, 2.5):
        u = P.a_per_v * vi
        x = u / math.expm1(u)
        expected = P.b_per_m2 / P.a_per_v ** 2 * (x - math.log(x) - 1.0)
        assert float(act.gamma_v2pm2(vi, P)) == pytest.approx(expected, rel=1e-12)
        assert float(act.gamma_v2pm2(-vi, P)) == float(act.gamma_v2pm2(vi, P))


def test_capacitance_is_the_derivative_of_charge_and_smooth_through_zero():
    v = np.linspace(-2.5, 2.5, 1001)
    h = 1e-6
    dq = (act.double_layer_charge_c(v + h, P) - act.double_layer_charge_c(v - h, P)) / (2 * h)
    np.testing.assert_allclose(act.double_layer_capacitance_f(v, P), dq, rtol=1e-6)
    # across the series/closed-form switch (u = 0.1) and through V = 0: continuous
    u_switch = 0.1 / P.a_per_v
    vv = np.array([u_switch * (1 - 1e-9), u_switch * (1 + 1e-9)])
    c = act.double_layer_capacitance_f(vv, P)
    assert c[0] == pytest.approx(c[1], rel=1e-9)
    assert np.all(np.isfinite(act.double_layer_capacitance_f([0.0, -0.0, 1e-300], P)))
    assert np.all(np.diff(act.double_layer_capacitance_f(np.linspace(0, 2.5, 500), P)) < 0)


def test_adsorption_capacitance_reading_is_even_and_integrates_to_its_charge():
    v = np.linspace(-0.2, 0.2, 401)
    ca = act.adsorption_capacitance_f(v, P)
    np.testing.assert_array_equal(ca, act.adsorption_capacitance_f(-v, P))
    # ~0.2 uF with Table 1's q1 (docs/model.md): negligible against C1
    assert float(act.adsorption_capacitance_f(0.0, P)) == pytest.approx(1.86e-7, rel=0.01)
    h = 1e-7
    vp = np.linspace(0.001, 0.2, 50)
    dq = (act.adsorption_charge_c(vp + h, P) - act.adsorption_charge_c(vp - h, P)) / (2 * h)
    np.testing.assert_allclose(act.adsorption_capacitance_f(vp, P), dq, rtol=1e-5)


def test_leakage_is_odd_polynomial_of_eq2():
    v = np.array([0.3, 1.0, 2.5])
    c = P.constants
    expected = c.leakage_y1_a_per_v * v + c.leakage_y2_a_per_v2 * v ** 2 + (
        c.leakage_y3_a_per_v3 * v ** 3)
    np.testing.assert_allclose(act.leakage_current_a(v, P), expected, rtol=1e-14)
    np.testing.assert_array_equal(act.leakage_current_a(-v, P), -act.leakage_current_a(v, P))


def test_bending_moment_reading_and_steady_values():
    # eq (3) with brackets fixed: M = W alpha0 kappa_e (2h E_b - V), h the half thickness
    v = 0.98
    c = P.constants
    e_b = math.sqrt(2 * float(act.gamma_v2pm2(v, P)))
    m = P.geometry.width_m * c.coupling_constant_j_per_c * c.dielectric_permittivity_f_per_m * (
        P.geometry.thickness_m * e_b - v)
    assert float(act.bending_moment_nm(v, P)) == pytest.approx(m, rel=1e-12)
    v_ss = act.steady_polymer_voltage_v(1.0, P)
    assert v_ss == pytest.approx(0.98, abs=0.005)
    k = float(act.static_curvature_1pm(v_ss, P))
    assert k == pytest.approx(8.3, abs=0.1)
    assert float(act.tip_deflection_from_curvature(k, 0.037)) == pytest.approx(5.7e-3, abs=0.1e-3)
    assert float(act.static_curvature_1pm(act.steady_polymer_voltage_v(1.25, P), P)) == (
        pytest.approx(9.4, abs=0.1))


def test_eq8_both_ways_and_arc_geometry():
    L = 0.037
    k = np.array([-20.0, -1.0, 0.0, 1e-6, 5.0, 20.0])
    d = act.deflection_from_curvature_eq8(k, L)
    np.testing.assert_allclose(act.curvature_from_deflection_eq8(d, L), k, rtol=1e-12,
                               atol=1e-15)
    # the circle of curvature k through the clamp passes through (L, d)
    r = 1 / k[k != 0]
    np.testing.assert_allclose(L ** 2 + (r - d[k != 0]) ** 2, r ** 2, rtol=1e-10)
    with pytest.raises(SimulationError):
        act.deflection_from_curvature_eq8(1.5 / L, L)
    x, dt = act.tip_position_from_curvature(k, L)
    np.testing.assert_allclose(x ** 2 + (dt - 1 / np.where(k == 0, np.inf, k)) ** 2 * (k != 0),
                               np.where(k != 0, 1 / np.where(k == 0, 1, k) ** 2, L ** 2),
                               rtol=1e-10)
    # small curvature: d -> k L^2 / 2 (linear beam), exact zero at k = 0
    assert float(act.tip_deflection_from_curvature(1e-6, L)) == pytest.approx(1e-6 * L * L / 2)
    assert float(act.tip_deflection_from_curvature(0.0, L)) == 0.0


def _reference(params, u_of_t, t_end, breaks=(), t_eval=None):
    """Radau at rtol 1e-10, restarted at every input discontinuity."""
    edges = [0.0, *[b for b in breaks if 0 < b < t_end], t_end]
    x = np.zeros(2)
    ts, xs = [], []
    for t0, t1 in zip(edges[:-1], edges[1:]):
        mid = 0.5 * (t0 + t1)
        te = t_eval[(t_eval > t0) & (t_eval <= t1)]
        # on a piece between breaks, a square wave is constant: evaluate it inside
        def fun(t, x, m=mid):
            return act.actuator_rhs(t, x, u_of_t(m if breaks else t), params)

        sol = solve_ivp(fun, (t0, t1), x, method='Radau', rtol=1e-10, atol=1e-13,
                        t_eval=te, dense_output=False)
        assert sol.success, sol.message
        ts.append(sol.t)
        xs.append(sol.y)
        x = solve_ivp(fun, (t0, t1), x, method='Radau', rtol=1e-10, atol=1e-13).y[:, -1]
    return np.concatenate(ts), np.concatenate(xs, axis=1)


@pytest.mark.parametrize('kind, amp, period, t_end', [
    ('square', 1.25, 15.0, 30.0),
    ('sine', 1.0, 12.5, 25.0),
])
def test_fixed_step_integrator_within_0p1_percent_of_tight_reference(kind, amp, period, t_end):
    n = int(round(t_end / DT))
    u = sample_waveform(kind, amp, period, n, DT)
    tr = {k: v[:, 0] for k, v in act.ActuatorSimulator(P, 1).run(u, DT).items() if v.ndim == 2}
    t = DT * np.arange(1, n + 1)
    if kind == 'square':
        def u_of_t(s):
            return amp if (s % period) < period / 2 else -amp
        breaks = [period / 2 * j for j in range(1, int(t_end / (period / 2)) + 1)]
    else:
        def u_of_t(s):
            return amp * math.sin(2 * math.pi * s / period)
        breaks = []
    t_eval = t[9::10]
    tr_t, xr = _reference(P, u_of_t, t_end, breaks, t_eval)
    np.testing.assert_allclose(tr_t, t_eval)
    v_ref, y_ref = xr
    sel = slice(9, None, 10)
    v_err = np.max(np.abs(tr['polymer_voltage_v'][sel] - v_ref)) / np.max(np.abs(v_ref))
    y_err = np.max(np.abs(tr['curvature_1pm'][sel] - y_ref)) / np.max(np.abs(y_ref))
    # the current uses the same held input on both sides
    i_ref = (tr['input_voltage_v'][sel] - v_ref) / P.resistance_ohm
    i_err = np.max(np.abs(tr['current_a'][sel] - i_ref)) / np.max(np.abs(i_ref))
    assert v_err <= 1e-3 and y_err <= 1e-3 and i_err <= 1e-3, (v_err, y_err, i_err)


def initial_current_after_reversal(params, amplitude_v, period_s=15.0, periods=4):
    """Table 3 protocol: peak current at a polarity reversal from periodic steady state."""
    dt = DT
    n = int(round(periods * period_s / dt))
    u = sample_waveform('square', amplitude_v, period_s, n, dt)
    tr = act.ActuatorSimulator(params, 1).run(u, DT)
    i_before = int(round((periods - 0.5) * period_s / dt)) - 1  # last step at +U
    v_before = tr['polymer_voltage_v'][i_before, 0]
    u_after = u[i_before + 1]
    assert u[i_before] == amplitude_v and u_after == -amplitude_v
    return abs(u_after - v_before) / params.resistance_ohm


TABLE3_MA = {1: (35.9, 70.2, 140.4), 2: (35.6, 69.6, 139.2), 3: (35.3, 72.2, 144.4)}
VOLTAGES = (0.6125, 1.25, 2.5)


@pytest.mark.parametrize('sample, tol', [(1, 0.05), (2, 0.06), (3, 0.06)])
def test_table3_initial_current(sample, tol):
    params = act.load_actuator_params(sample=sample)
    for volts, paper_ma in zip(VOLTAGES, TABLE3_MA[sample]):
        i0_ma = 1e3 * initial_current_after_reversal(params, volts)
        assert abs(i0_ma - paper_ma) / paper_ma <= tol, (sample, volts, i0_ma, paper_ma)


def test_table3_sample1_matches_the_hand_analysis():
    # the hand analysis I0 = (U + V_ss) / R (docs/model.md) gives 34.8, 70.4, 136.4 mA
    got = [1e3 * initial_current_after_reversal(P, v) for v in VOLTAGES]
    np.testing.assert_allclose(got, [34.8, 70.4, 136.4], atol=0.15)


@pytest.mark.parametrize('volts', [0.6125, 1.25, 2.5])
def test_dc_current_equals_leakage_at_steady_potential(volts):
    v_ss = act.steady_polymer_voltage_v(volts, P)
    n = int(40.0 / DT)
    tr = act.ActuatorSimulator(P, 1).run(np.full(n, volts), DT)
    i_dc = tr['current_a'][-1, 0]
    assert i_dc == pytest.approx((volts - v_ss) / P.resistance_ohm, rel=1e-4)
    assert i_dc == pytest.approx(float(act.leakage_current_a(v_ss, P)), rel=1e-4)


def test_step_response_current_peaks_then_decays_and_curvature_lags():
    volts = 1.25
    n = int(20.0 / DT)
    tr = act.ActuatorSimulator(P, 1).run(np.full(n, volts), DT)
    i = tr['current_a'][:, 0]
    assert np.argmax(i) == 0 and i[0] == pytest.approx(volts / P.resistance_ohm, rel=2e-3)
    assert np.all(np.diff(i) <= 0) and np.all(np.diff(i[:5000]) < 0)
    v = tr['polymer_voltage_v'][:, 0]
    y = tr['curvature_1pm'][:, 0]
    # independent lag filter of the static curvature along the simulated V(t):
    # exact for piecewise-linear forcing (first-order hold)
    ys = act.static_curvature_1pm(np.concatenate([[0.0], v]), P)
    tm = P.constants.mechanical_time_constant_s
    e = math.exp(-DT / tm)
    g = tm / DT * (1 - e)
    yl = np.zeros(n + 1)
    for k in range(n):
        yl[k + 1] = e * yl[k] + (1 - g) * ys[k + 1] + (g - e) * ys[k]
    np.testing.assert_allclose(y, yl[1:], atol=1e-4 * np.max(ys))
    assert np.all(y <= ys[1:] + 1e-12)         # lags behind its static value
    assert y[-1] == pytest.approx(float(act.static_curvature_1pm(v[-1], P)), rel=1e-6)


def test_mirrored_input_gives_exactly_mirrored_response():
    n = int(20.0 / DT)
    u = sample_waveform('square', 1.25, 15.0, n, DT)
    a = act.ActuatorSimulator(P, 1).run(u, DT)
    b = act.ActuatorSimulator(P, 1).run(-u, DT)
    for key in ('polymer_voltage_v', 'current_a', 'curvature_1pm', 'tip_deflection_m'):
        np.testing.assert_array_equal(b[key], -a[key])


def test_energy_balance_over_square_wave():
    n = int(30.0 / DT)
    u = sample_waveform('square', 1.25, 15.0, n, DT)
    sim = act.ActuatorSimulator(P, 1)
    tr = sim.run(u, DT)
    v = np.concatenate([[0.0], tr['polymer_voltage_v'][:, 0]])
    # over each step the input is held: power in and dissipation with the trapezoid rule
    # on the continuous state, I_k(t) = (u_k - V(t))/R
    i0 = (u - v[:-1]) / P.resistance_ohm
    i1 = (u - v[1:]) / P.resistance_ohm
    e_in = np.sum(0.5 * DT * u * (i0 + i1))
    e_r = np.sum(0.5 * DT * P.resistance_ohm * (i0 ** 2 + i1 ** 2))
    yv = act.leakage_current_a(v, P) * v
    e_y = np.sum(0.5 * DT * (yv[:-1] + yv[1:]))
    e_stored = float(act.stored_energy_j(v[-1], P)[0])
    assert e_in > 0 and e_stored > 0
    assert e_in == pytest.approx(e_stored + e_r + e_y, rel=1e-5)


def test_rc_limit_matches_analytic_solution():
    c_f = 0.04
    consts = P.constants.__class__(**{
        **P.constants.__dict__, 'leakage_y1_a_per_v': 0.0, 'leakage_y2_a_per_v2': 0.0,
        'leakage_y3_a_per_v3': 0.0, 'adsorption_charge_c_per_m2': 0.0})
    params = replace(P, constants=consts, linear_capacitance_f=c_f)
    volts = 1.0
    n = int(10.0 / DT)
    tr = act.ActuatorSimulator(params, 1).run(np.full(n, volts), DT)
    t = tr['time_s']
    tau = params.resistance_ohm * c_f
    # Heun on y' = -y/tau: local error z^3/6 (z = h/tau), so the relative error of the
    # decaying part grows as t h^2 / (6 tau^3): 5e-7 at t = 10 s
    rel = 1.2 * t * DT ** 2 / (6 * tau ** 3)
    i_exact = volts / params.resistance_ohm * np.exp(-t / tau)
    assert np.all(np.abs(tr['current_a'][:, 0] - i_exact) <= rel * i_exact)
    v_exact = volts * (1 - np.exp(-t / tau))
    err_v = np.abs(tr['polymer_voltage_v'][:, 0] - v_exact)
    assert np.all(err_v <= rel * volts * np.exp(-t / tau))


def test_step_api_matches_batch_run_and_validates_input():
    n = 500
    u = np.column_stack([np.full(n, 1.0), np.full(n, -0.5), np.zeros(n), np.full(n, 2.5)])
    batch = act.ActuatorSimulator(P, 4).run(u, DT)
    sim = act.ActuatorSimulator(P, 4)
    for k in range(n):
        st = sim.step(DT, u[k])
    np.testing.assert_array_equal(st.polymer_voltage_v, batch['polymer_voltage_v'][-1])
    np.testing.assert_array_equal(st.curvature_1pm, batch['curvature_1pm'][-1])
    assert st.time_s == pytest.approx(n * DT)
    # the compiled snapshot's current and deflection against the closed forms
    np.testing.assert_allclose(st.current_a, batch['current_a'][-1], rtol=1e-13, atol=0)
    np.testing.assert_allclose(st.tip_deflection_m, act.tip_deflection_from_curvature(
        st.curvature_1pm, P.geometry.length_m), rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(st.input_voltage_v, u[-1])
    before = sim.state
    for bad in ([1.0, 2.0], [np.nan, 0, 0, 0], [np.inf, 0, 0, 0],
                np.array([0.0, np.nan, 0.0, 0.0])):           # (the fast path's own check)
        with pytest.raises(SimulationError):
            sim.step(DT, bad)
    np.testing.assert_array_equal(sim.state.polymer_voltage_v, before.polymer_voltage_v)
    with pytest.raises(SimulationError):
        sim.step(0.0, np.zeros(4))


def test_public_rhs_matches_compiled_step_derivative():
    x = np.array([0.3, -1.1, 2.0, 0.0, 1.0, -2.0, 3.0, 0.5])
    u = np.array([1.0, -1.0, 2.5, 0.2])
    f = act.actuator_rhs(0.0, x, u, P)
    v = x[:4]
    cap = act.double_layer_capacitance_f(v, P) + act.adsorption_capacitance_f(v, P)
    dv = ((u - v) / P.resistance_ohm - act.leakage_current_a(v, P)) / cap
    dy = (act.static_curvature_1pm(v, P) - x[4:]) / P.constants.mechanical_time_constant_s
    np.testing.assert_allclose(f, np.concatenate([dv, dy]), rtol=1e-12)


def test_tabulated_rhs_of_the_integrator_matches_closed_forms():
    rng = np.random.default_rng(1)
    v = np.concatenate([rng.uniform(-4.9, 4.9, 2000), [0.0, 1e-9, -1e-9, 4.99995],
                        rng.uniform(-8, 8, 50)])            # beyond the table: closed forms
    y = rng.uniform(-10, 10, v.size)
    u = rng.uniform(-2.5, 2.5, v.size)
    x = np.concatenate([v, y])
    exact = act.actuator_rhs(0.0, x, u, P)
    tab = act.actuator_rhs(0.0, x, u, P, exact=False)
    scale = np.abs(exact).reshape(2, -1).max(axis=1).repeat(v.size)
    assert np.max(np.abs(tab - exact) / scale) < 2e-7
    np.testing.assert_array_equal(act.actuator_rhs(0.0, -x, -u, P, exact=False), -tab)


def test_step_state_does_not_alias_the_simulator():
    sim = act.ActuatorSimulator(P, 2)
    held = sim.step(DT, np.array([1.0, -1.0])).input_voltage_v
    applied = sim.input_voltage_v
    sim.step(DT, np.zeros(2))
    np.testing.assert_array_equal(held, [1.0, -1.0])           # the snapshot kept its values
    np.testing.assert_array_equal(applied, [1.0, -1.0])        # and so did the attribute read
    np.testing.assert_array_equal(sim.input_voltage_v, [0.0, 0.0])
    for bad_dt in ([DT], 'x', math.nan, -DT):
        with pytest.raises(SimulationError, match='dt_s'):
            sim.step(bad_dt, np.zeros(2))


@pytest.mark.parametrize('u', [1e-6, 0.3, -1.0, 2.5, -5.0])
def test_the_dc_steady_state_balances_eq_1_and_without_leakage_is_the_input(u):
    # (U - V)/R = Y(V): the residual against the current that flows, to rounding
    v = act.steady_polymer_voltage_v(u, P)
    i = (u - v) / P.resistance_ohm
    assert abs(i - float(act.leakage_current_a(v, P))) <= 1e-12 * max(abs(i), 1e-9)
    assert 0.0 < v / u <= 1.0
    # no leakage: no DC current, so V = U (the cubic's leading terms vanish)
    dry = replace(P, constants=replace(P.constants, leakage_y1_a_per_v=0.0,
                                       leakage_y2_a_per_v2=0.0, leakage_y3_a_per_v3=0.0))
    assert act.steady_polymer_voltage_v(u, dry) == u
