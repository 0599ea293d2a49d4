"""Injected faults (model/faults.py) against their own hand computations.

Each fault is what it does to eqs (1)-(5): an open circuit draws nothing, a short draws
U / R and bends nothing, a cracked electrode raises R, a drying strip's bending fades as
exp(-rate t), a stuck strip does not move. The references are closed forms, a scalar
root and an independent scipy solve of the circuit, never the simulator itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model import faults as fl
from ipmc_motor_ros.model import motor as mm
from ipmc_motor_ros.model.errors import ConfigError

H = 1e-3


@pytest.fixture(scope='module')
def sim():
    return mm.MotorSimulator(mm.load_motor_config('paper_stepping'))


@pytest.fixture
def fresh(sim):
    sim.set_faults(fl.Faults())
    sim.reset()
    yield sim
    sim.set_faults(fl.Faults())
    sim.reset()


def hold(sim, u, seconds, h=H):
    n = int(round(seconds / h))
    return sim.advance(h, n, np.asarray(u, dtype=float))


def resistances(sim):
    c = sim.config.actuator.constants
    return c.electrode_resistance_ohm, c.diffusion_resistance_ohm


def test_a_short_draws_u_over_ra_and_bends_nothing(fresh):
    ra, rc = resistances(fresh)
    fresh.set_faults(fl.Faults().with_actuator(0, short_circuit=True)
                     .with_actuator(1, short_circuit=True, resistance_factor=3.0))
    st = hold(fresh, [1.0, -1.5, 0.0, 0.0], 2.0)
    # the bridge between the electrodes: the drive's current through the electrodes alone
    assert st.current_a[0] == pytest.approx(1.0 / ra, rel=1e-12)
    assert st.current_a[1] == pytest.approx(-1.5 / (3.0 * ra), rel=1e-12)
    assert st.polymer_voltage_v[0] == 0.0 and st.polymer_voltage_v[1] == 0.0
    assert st.curvature_1pm[0] == 0.0 and abs(st.tip_deflection_m[0]) < 1e-15


def test_a_shorted_charged_strip_discharges_through_its_rc(fresh):
    params = fresh.config.actuator
    ra, rc = resistances(fresh)
    v0 = hold(fresh, [1.0, 0, 0, 0], 8.0).polymer_voltage_v[0]
    fresh.set_faults(fl.Faults().with_actuator(0, short_circuit=True))
    st = hold(fresh, [1.0, 0, 0, 0], 0.5)

    def rhs(t, v):                                     # dV/dt = (-V / Rc - Y(V)) / (C1 + Ca)
        cap = act.double_layer_capacitance_f(v, params) + act.adsorption_capacitance_f(
            v, params)
        return (-v / rc - act.leakage_current_a(v, params)) / cap

    ref = solve_ivp(rhs, (0.0, 0.5), [v0], method='Radau', rtol=1e-11, atol=1e-14).y[0, -1]
    assert ref < 0.9 * v0
    assert st.polymer_voltage_v[0] == pytest.approx(ref, rel=1e-5)
    assert st.current_a[0] == pytest.approx(1.0 / ra, rel=1e-12)
    hold(fresh, [1.0, 0, 0, 0], 20.0)
    late = hold(fresh, [1.0, 0, 0, 0], 0.1)
    assert abs(late.polymer_voltage_v[0]) < 1e-6 * v0 and abs(late.curvature_1pm[0]) < 1e-3


def test_an_open_circuit_draws_nothing_and_discharges_through_the_leakage(fresh):
    params = fresh.config.actuator
    fresh.set_faults(fl.Faults().with_actuator(0, open_circuit=True))
    st = hold(fresh, [2.0, 0, 0, 0], 1.0)              # from rest: nothing happens
    assert st.current_a[0] == 0.0 and st.polymer_voltage_v[0] == 0.0
    assert abs(st.tip_deflection_m[0]) < 1e-15
    fresh.set_faults(fl.Faults())
    v0 = hold(fresh, [1.0, 0, 0, 0], 5.0).polymer_voltage_v[0]
    fresh.set_faults(fl.Faults().with_actuator(0, open_circuit=True))
    st = hold(fresh, [1.0, 0, 0, 0], 3.0)

    def rhs(t, v):                                     # dV/dt = -Y(V) / (C1 + Ca)
        cap = act.double_layer_capacitance_f(v, params) + act.adsorption_capacitance_f(
            v, params)
        return -act.leakage_current_a(v, params) / cap

    ref = solve_ivp(rhs, (0.0, 3.0), [v0], method='Radau', rtol=1e-11, atol=1e-14).y[0, -1]
    assert st.current_a[0] == 0.0
    assert ref < 0.99 * v0                              # it does discharge
    assert st.polymer_voltage_v[0] == pytest.approx(ref, rel=1e-6)


def test_a_cracked_electrode_lowers_the_steady_current_as_the_circuit_says(fresh):
    params = fresh.config.actuator
    ra, rc = resistances(fresh)
    factor, u = 5.0, 1.0
    r = factor * ra + rc
    fresh.set_faults(fl.Faults().with_actuator(0, resistance_factor=factor))
    first = hold(fresh, [u, 0, 0, 0], H)                # the first step: nearly U / R
    assert first.current_a[0] == pytest.approx(u / r, rel=2e-3)
    st = hold(fresh, [u, 0, 0, 0], 120.0, h=1e-2)
    # steady state: (U - V) / R = Y(V)
    v = brentq(lambda x: (u - x) / r - float(act.leakage_current_a(x, params)), 0.0, u,
               xtol=1e-15)
    assert st.polymer_voltage_v[0] == pytest.approx(v, rel=1e-6)
    assert st.current_a[0] == pytest.approx((u - v) / r, rel=1e-5)


def test_a_drying_strip_bends_less_as_exp_minus_rate_t(fresh):
    tm = fresh.config.actuator.constants.mechanical_time_constant_s
    before = hold(fresh, [1.0, 0, 0, 0], 30.0)
    ys = before.curvature_1pm[0]
    rate, t = 0.2, 4.0
    fresh.set_faults(fl.Faults().with_actuator(0, dehydration_rate_per_s=rate))
    st = hold(fresh, [1.0, 0, 0, 0], t)
    assert fresh.hydration[0] == pytest.approx(math.exp(-rate * t), rel=1e-12)
    assert fresh.hydration[1] == 1.0
    # y' = (ys e^{-rt} - y) / Tm from y(0) = ys
    expected = ys * (math.exp(-rate * t) - rate * tm * math.exp(-t / tm)) / (1 - rate * tm)
    assert st.curvature_1pm[0] == pytest.approx(expected, rel=1e-4)
    # the circuit is kept: the steady current of the wet strip
    assert st.current_a[0] == pytest.approx(before.current_a[0], rel=1e-6)
    fresh.reset()                                       # a reset wets it again
    assert fresh.hydration[0] == 1.0


def test_a_stuck_strip_does_not_move_and_its_circuit_goes_on(fresh):
    cfg = fresh.config
    drive = dr.OpenLoopDrive.from_config(cfg)
    u = drive.series(8000, H)
    healthy = fresh.run(u, H)
    fresh.reset()
    first = fresh.run(u[:3000], H)
    tip = fresh.tip_positions_m()[1].copy()
    fresh.set_faults(fl.Faults().with_actuator(1, stuck=True))
    rest = fresh.run(u[3000:], H)
    assert np.all(rest['tip_deflection_m'][:, 1] == first['tip_deflection_m'][-1, 1])
    assert np.all(rest['tip_velocity_mps'][:, 1] == 0.0)
    assert np.array_equal(fresh.tip_positions_m()[1], tip)
    np.testing.assert_allclose(rest['current_a'][:, 1], healthy['current_a'][3000:, 1],
                               rtol=1e-12, atol=0.0)
    assert fresh.deepest_penetration_m < mm.PENETRATION_LIMIT_M


def test_the_energy_ledger_closes_with_faults(fresh):
    fresh.set_faults(fl.Faults().with_actuator(0, open_circuit=True)
                     .with_actuator(1, resistance_factor=4.0)
                     .with_actuator(2, dehydration_rate_per_s=0.1))
    u = dr.OpenLoopDrive.from_config(fresh.config).series(5000, H)
    fresh.run(u, H)
    fresh.set_faults(fl.Faults().with_actuator(3, short_circuit=True))
    fresh.run(u, H)
    e = fresh.energy()
    spent = e.electrical_stored_j + e.resistive_loss_j + e.leakage_loss_j
    assert e.electrical_input_j == pytest.approx(spent, rel=1e-5)


def test_fault_values_are_checked():
    with pytest.raises(ConfigError, match=r'resistance_factor = 0.0 is out of range \[0.01,'):
        fl.ActuatorFault(resistance_factor=0.0)
    with pytest.raises(ConfigError, match='open_circuit and short_circuit together'):
        fl.ActuatorFault(open_circuit=True, short_circuit=True)
    with pytest.raises(ConfigError, match='must be true or false'):
        fl.ActuatorFault(stuck=1)
    with pytest.raises(ConfigError, match='command_delay_s = -1'):
        fl.Faults(command_delay_s=-1.0)


def test_faults_for_more_actuators_than_the_motor_are_refused(fresh):
    with pytest.raises(ConfigError, match='faults for 5 actuators, the motor has 4'):
        fresh.set_faults(fl.Faults().with_actuator(4, stuck=True))


# ------------------------------------------------------------------ encoder and commands
def test_an_encoder_dropout_reads_nothing_and_a_frozen_one_repeats_its_count():
    enc = fl.FaultyEncoder(dr.Encoder(4096, velocity_filter_s=0.0))
    assert enc.read(0.10, 0.0) is not None
    enc.set_fault(fl.EncoderFault(dropout=True))
    assert enc.read(0.20, 0.1) is None
    enc.set_fault(fl.EncoderFault(frozen=True))
    a, _ = enc.read(0.30, 0.2)
    b, vb = enc.read(0.50, 0.3)
    c, vc = enc.read(0.90, 0.4)
    res = 2 * math.pi / 4096
    assert a == b == c == pytest.approx(round(0.30 / res) * res)
    assert vb == 0.0 and vc == 0.0                      # raw differences of one count
    enc.set_fault(fl.EncoderFault())
    assert enc.read(0.90, 0.5)[0] == pytest.approx(round(0.90 / res) * res)


def test_extra_encoder_noise_has_the_standard_deviation_asked():
    enc = fl.FaultyEncoder(dr.Encoder(4096, velocity_filter_s=0.0),
                           fl.EncoderFault(extra_noise_counts=5.0), seed=3)
    res = 2 * math.pi / 4096
    err = np.array([enc.read(1.0, 0.01 * i)[0] - 1.0 for i in range(20000)]) / res
    # 5 counts of Gaussian noise plus the count's own rounding (1/12 count^2)
    assert np.std(err) == pytest.approx(math.sqrt(25.0 + 1.0 / 12.0), rel=0.03)


def test_a_delayed_command_takes_effect_delay_later():
    path = fl.CommandDelay(0.5, initial=0.0)
    path.send(1.0, 'a')
    path.send(1.2, 'b')
    assert path.at(1.4) == 0.0 and path.in_flight == 2
    assert path.at(1.5) == 'a'
    assert path.at(1.69) == 'a' and path.at(1.7) == 'b' and path.in_flight == 0
    now = fl.CommandDelay(0.0, initial=0.0)
    now.send(2.0, 'c')
    assert now.at(2.0) == 'c'


@pytest.mark.parametrize('text, target, name, value, at', [
    ('2:open', 'actuator', 'open_circuit', True, 0.0),
    ('1:resistance=5@10', 'actuator', 'resistance_factor', 5.0, 10.0),
    ('4:dehydration=0.01', 'actuator', 'dehydration_rate_per_s', 0.01, 0.0),
    ('3:stuck=false@2.5', 'actuator', 'stuck', False, 2.5),
    ('encoder:noise=3', 'encoder', 'extra_noise_counts', 3.0, 0.0),
    ('command:delay=0.25@1', 'command', 'delay', 0.25, 1.0),
])
def test_fault_texts_parse(text, target, name, value, at):
    f = fl.parse_fault(text, 4)
    assert (f.target, f.name, f.value, f.at_s) == (target, name, value, at)


@pytest.mark.parametrize('text, words', [
    ('5:open', 'actuator 5 is not in the motor (1-4)'),
    ('2:melt', "'melt' is not a actuator fault"),
    ('1:resistance', 'resistance needs a value'),
    ('1:resistance=-2', 'resistance_factor = -2.0 is out of range [0.01, 10000]'),
    ('encoder', 'expected TARGET:WORD'),
    ('2:open@soon', "@'soon' is not a time"),
])
def test_bad_fault_texts_are_one_clear_error(text, words):
    with pytest.raises(ConfigError) as exc:
        fl.parse_fault(text, 4)
    assert words in str(exc.value) and '\n' not in str(exc.value)


# ------------------------------------------------------------------ the closed loop
def test_the_closed_loop_detects_a_frozen_encoder_as_a_stall_and_stops(fresh):
    from ipmc_motor_ros.model.loop import run_closed_loop
    cfg = fresh.config
    s = dr.DriveSettings.from_config(cfg, mode='closed_loop', command='position', direction=1,
                                     ramp_s=0.0, encoder_timeout_s=0.5, stall_timeout_s=5.0)
    drive = dr.MotorDrive(cfg, s)
    drive.set_position(4 * cfg.stage_angle_rad)
    tr = run_closed_loop(fresh, drive, dr.Encoder(4096, velocity_filter_s=0.05), 16.0,
                         timed=[fl.parse_fault('encoder:frozen@4', cfg.n_actuators)])
    t, states = tr['time_s'], tr['drive_state'].astype(str)
    assert np.all(states[t < 4.0] == 'running')
    stalled = np.flatnonzero(states == 'stalled')
    # the frozen count stops the progress: 5 s after the last quarter stage it read (at
    # most 4 s), 0 V
    assert stalled.size and 4.0 + 1.0 < t[stalled[0]] <= 4.0 + 5.0 + 0.02
    assert np.all(states[stalled[0]:] == 'stalled')
    assert tr['rotor_angle_rad'][stalled[0]] > tr['encoder_angle_rad'][-1]   # it moved on
    # holding at the frozen reading: no push, the rotor stops
    late = tr['rotor_angle_rad'][t >= t[stalled[0]] + 2.0]
    assert np.ptp(late) < 0.02 * cfg.stage_angle_rad


def test_timed_faults_and_a_delay_in_an_open_loop_run(fresh):
    cfg = fresh.config
    u = dr.OpenLoopDrive.from_config(cfg).series(3000, H)
    timed = [fl.parse_fault(x, 4) for x in ('2:open@1.2', 'command:delay=0.25')]
    tr = fl.run_with_faults(fresh, u, H, timed, dr.Encoder(4096, velocity_filter_s=0.0))
    t = tr['time_s']
    k = int(round(0.25 / H))                           # the delay in steps
    np.testing.assert_array_equal(tr['input_voltage_v'][k:], u[:-k])
    assert not np.any(tr['input_voltage_v'][:k])
    assert np.any(tr['current_a'][t <= 1.2, 1] != 0.0)
    assert np.all(tr['current_a'][t > 1.2 + H / 2, 1] == 0.0)
    res = 2 * math.pi / 4096
    np.testing.assert_allclose(tr['encoder_angle_rad'],
                               np.floor(tr['rotor_angle_rad'] / res + 0.5) * res)
    assert fresh.faults.actuator(1).open_circuit and fresh.faults.command_delay_s == 0.25


def test_a_frozen_encoder_with_its_own_noise_still_repeats_one_count():
    enc = fl.FaultyEncoder(dr.Encoder(4096, velocity_filter_s=0.0, noise_counts=3.0, seed=1),
                           fl.EncoderFault(frozen=True), seed=2)
    reads = [enc.read(0.5 + 0.01 * i, 0.01 * i) for i in range(50)]
    assert len({a for a, _ in reads}) == 1 and all(v == 0.0 for _, v in reads[1:])
