"""Whole-motor behaviour: stepping, stall, speed vs Ts, contact quality, energy, closed loop."""

import dataclasses
import math

import numpy as np
import pytest

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model import motor as mm
from ipmc_motor_ros.model.errors import ConfigError, SimulationError

DT = 1e-3


@pytest.fixture(scope='module')
def stepping(tmp_path_factory):
    cfg = mm.load_motor_config('paper_stepping')
    return mm.MotorSimulator(cfg, cache_dir=str(tmp_path_factory.mktemp('cache')))


@pytest.fixture(scope='module')
def literal(tmp_path_factory):
    cfg = mm.load_motor_config('paper_literal')
    return mm.MotorSimulator(cfg, cache_dir=str(tmp_path_factory.mktemp('cache')))


def open_loop(sim, period_s=12.5, periods=4, load=0.0, direction=1, amplitude_v=1.0):
    sim.reset()
    sim.load_torque_nm = load
    drive = dr.OpenLoopDrive.from_config(sim.config, period_s=period_s, direction=direction,
                                         amplitude_v=amplitude_v)
    n = int(round(periods * period_s / DT))
    return sim.run(drive.series(n, DT))


def stage_increments_deg(trace, period_s):
    per = int(round(period_s / 2 / DT))
    ends = np.degrees(trace['rotor_angle_rad'][per - 1::per])
    return np.diff(np.concatenate([[0.0], ends]))


def test_shipped_configs_and_errors(tmp_path):
    assert {'paper_literal', 'paper_stepping'} <= set(mm.available_configs())
    with pytest.raises(ConfigError, match='unknown motor config'):
        mm.load_motor_config('paper_nope')
    with pytest.raises(ConfigError, match='not found'):
        mm.load_motor_config(tmp_path / 'missing.yaml')
    text = (mm.models_dir() / 'paper_stepping.yaml').read_text()
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text.replace('polarity: [1, 1, -1, -1]', 'polarity: [1, 1, -1]'))
    with pytest.raises(ConfigError, match='polarity'):
        mm.load_motor_config(bad)
    bad.write_text(text.replace('viscous_friction_nms: 1.0e-6', 'viscous_friction_nms: -1.0'))
    with pytest.raises(ConfigError, match='viscous_friction_nms'):
        mm.load_motor_config(bad)
    cfg = mm.load_motor_config('paper_stepping')
    assert cfg.n_actuators == 4 and cfg.stage_angle_rad == pytest.approx(math.pi / 2)
    assert len(cfg.deviations) >= 3          # the README's list comes from here


def test_paper_stepping_makes_90_degree_stages(stepping):
    tr = open_loop(stepping, periods=4)
    inc = stage_increments_deg(tr, 12.5)
    assert len(inc) == 8
    np.testing.assert_allclose(inc, 90.0, atol=5.0)
    assert stepping.deepest_penetration_m < 1e-6
    # the paper's principle: in stage 1 actuators 1 and 3 push, 2 and 4 do not, then swap
    f = tr['contact_force_n']
    first, second = slice(0, 6250), slice(6250, 12500)
    assert f[first, 0].max() > 0 and f[first, 2].max() > 0
    assert f[first, 1].max() == 0 and f[first, 3].max() == 0
    assert f[second, 1].max() > 0 and f[second, 3].max() > 0
    # mean speed: 180 deg per period, 2.4 rpm
    speed = tr['rotor_angle_rad'][-1] / tr['time_s'][-1]
    assert speed * 60 / (2 * math.pi) == pytest.approx(2.4, rel=0.01)   # the tip-only model too


#: The nominal run (paper drive, 4 periods) of the strip linear about its arc, which the
#: geometrically exact strip replaced (commit 8da1571, this test's stage arithmetic): a
#: reference of another model, kept as data, since that kernel is gone.
LINEAR_STRIP_STAGES_DEG = (92.676, 89.034, 89.993, 90.0, 90.0, 90.0, 90.0, 90.0)
LINEAR_STRIP_SPEED_RADPS = 0.250939          # mean speed after the first stage


def test_the_exact_strip_keeps_the_small_deflection_results(stepping):
    # deflections are small in the nominal run (3.9 % of L elastic): within 1 % of the
    # linear strip's stage angles and speed
    tr = open_loop(stepping, periods=4)
    inc = stage_increments_deg(tr, 12.5)
    np.testing.assert_allclose(inc, LINEAR_STRIP_STAGES_DEG, rtol=0.01)
    per = int(round(12.5 / 2 / DT))
    speed = (tr['rotor_angle_rad'][-1] - tr['rotor_angle_rad'][per - 1]) / (
        tr['time_s'][-1] - tr['time_s'][per - 1])
    assert speed == pytest.approx(LINEAR_STRIP_SPEED_RADPS, rel=0.01)


def test_teeth_are_handed_over_1_to_4_and_3_to_2(stepping):
    # Paper section 3.2 (Fig 10): "pushing the rotor tooth through the actuator 1 and then
    # taking it over the actuator 4. In the same cycle the second tooth is pushed by the
    # actuator 3 and taken by the actuator 2."
    cfg = stepping.config
    stepping.reset()
    u = dr.OpenLoopDrive.from_config(cfg).series(int(round(cfg.drive.period_s / DT)), DT)
    stage_len = u.shape[0] // 2
    rotor = cfg.rotor
    half = 0.5 * rotor.tooth_length_m
    pusher = {}                 # (stage, tooth) -> set of 1-based actuators
    sequence = {1: [], 2: []}   # tooth -> actuators pushing it, in time order
    for i in range(u.shape[0]):
        st = stepping.step(DT, u[i])
        for c in stepping.contacts():
            if c.tooth < 0:
                continue
            # where on the tooth: its frame turns with the rotor (rho radial, tau along
            # the rotation); a push that turns the rotor forward acts on the rear side
            psi = st.rotor_angle_rad + cfg.rotor_dynamics.initial_angle_rad \
                + 2 * math.pi * c.tooth / rotor.n_teeth
            tau = -c.point_m[0] * math.sin(psi) + c.point_m[1] * math.cos(psi)
            assert tau < -half + 1e-5, (i * DT, c)              # never the front flank
            torque = -(c.point_m[0] * c.force_n[1] - c.point_m[1] * c.force_n[0])
            if torque <= 0.0:
                continue
            tooth = c.tooth + 1
            pusher.setdefault((i // stage_len, tooth), set()).add(c.strip + 1)
            if not sequence[tooth] or sequence[tooth][-1] != c.strip + 1:
                sequence[tooth].append(c.strip + 1)
    assert pusher == {(0, 1): {1}, (0, 2): {3}, (1, 1): {4}, (1, 2): {2}}
    assert sequence == {1: [1, 4], 2: [3, 2]}
    assert stepping.deepest_penetration_m < 1e-6


def test_reversed_phase_order_still_turns_forward(stepping):
    # the tilted, pawl-like strips push one way only: reversing the phase order swaps the
    # stage order (the first stage is lost), it does not reverse the rotation
    inc = stage_increments_deg(open_loop(stepping, periods=4, direction=-1), 12.5)
    assert inc[0] < 10.0
    np.testing.assert_allclose(inc[2:], 90.0, atol=5.0)


def test_paper_literal_rocks_a_few_degrees_and_never_steps(literal):
    # Table 4's ring: the tips reach 0.4 mm into the 0.75 mm teeth; each push turns the
    # ring a few degrees, then the strip's tip wedges between the flank and the ring and
    # the next phase rocks it back: no stage is ever made.
    tr = open_loop(literal, periods=4)
    ang = np.degrees(tr['rotor_angle_rad'])
    assert np.ptp(ang) > 2.0                          # it is pushed
    assert np.max(np.abs(ang)) < 10.0                 # ... but never a stage (90 deg)
    assert tr['contact_force_n'].max() > 0
    assert literal.deepest_penetration_m < 1e-6


@pytest.mark.slow            # (10 s here: motor runs at three periods and below)
def test_speed_scales_as_inverse_period_then_steps_are_lost(stepping):
    speeds = {}
    for ts in (12.5, 16.0, 25.0):
        tr = open_loop(stepping, period_s=ts, periods=3)
        # 180 deg per period after the first stage (the start adds a few degrees), within
        # 1 %, as the tip-only contact model had it
        inc = stage_increments_deg(tr, ts)
        speeds[ts] = math.radians(np.mean(inc[1:])) / (0.5 * ts)
        assert speeds[ts] * ts == pytest.approx(math.pi, rel=0.01)

    def full_steps(ts):
        inc = stage_increments_deg(open_loop(stepping, period_s=ts, periods=3), ts)
        return bool(np.all(np.abs(inc[1:] - 90.0) < 5.0))

    lo, hi = 5.0, 12.5          # loses steps at 5 s, keeps them at 12.5 s
    assert full_steps(hi) and not full_steps(lo)
    for _ in range(5):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if full_steps(mid) else (mid, hi)
    max_step_rate = 2.0 / hi    # stages per second
    assert 0.16 <= max_step_rate < 0.4
    print(f'max step rate {max_step_rate:.3f} stages/s (Ts = {hi:.2f} s)')



@pytest.mark.slow
def test_the_step_rate_limit_is_where_steady_steps_end(stepping):
    from ipmc_motor_ros.model import characterize as ch
    # (the scan to 0.01 s and down to 5 s: benchmarks/bench_motor.py; here to 0.1 s)
    lim = ch.step_rate_limit(stepping, 12.5, 9.0, spacings_s=(0.5, 0.1))
    assert lim.resolution_s == 0.1 and lim.also_full_s == ()
    assert 9.0 < lim.period_s < 12.5
    # on the test's own stage angles over 16 stages: at the limit every stage after the
    # start's two is 90 deg; 0.1 s shorter, stages are lost (not merely short)
    inc = stage_increments_deg(open_loop(stepping, period_s=lim.period_s, periods=8),
                               lim.period_s)
    assert np.all(np.abs(inc[2:] - 90.0) < 5.0)
    short = lim.period_s - lim.resolution_s
    inc = stage_increments_deg(open_loop(stepping, period_s=short, periods=8), short)
    assert np.any(np.abs(inc[2:] - 90.0) > 45.0)


def test_the_step_rate_scan_refines_in_each_spacing_and_reports_what_steps_again(
        monkeypatch):
    # the scan alone, on a stepping verdict the test writes: steps at Ts >= 10.37 s and
    # again in 9.3-9.6 s (a region a bisection would land in or miss by chance)
    from types import SimpleNamespace

    from ipmc_motor_ros.model import characterize as ch
    tried = []

    def steps(sim, ts, load):
        tried.append(ts)
        return ts >= 10.37 - 1e-9 or 9.3 - 1e-9 <= ts <= 9.6 + 1e-9
    monkeypatch.setattr(ch, 'steps_steadily', steps)
    sim = SimpleNamespace(config=SimpleNamespace(name='stub'))
    lim = ch.step_rate_limit(sim, 12.5, 9.0)
    assert lim.period_s == pytest.approx(10.37) and lim.resolution_s == 0.01
    assert lim.also_full_s == (9.5,)             # (on the 0.5 s grid, below the first loss)
    assert 10.36 in [round(t, 2) for t in tried]           # the first loss at 0.01 s
    with pytest.raises(ch.SimulationError, match='does not step'):
        ch.step_rate_limit(sim, 9.8, 9.0)


@pytest.mark.slow
def test_steady_stepping_is_judged_after_the_start(stepping):
    # a 2 deg tilt moves the handoff position away from the shipped start: its first two
    # stages are lost to the start, and then it steps 90 deg in every stage; a 7 deg tilt
    # loses stages all along
    from ipmc_motor_ros.model import characterize as ch
    cfg = stepping.config

    def tilted(deg):
        c = dataclasses.replace(cfg, stator=dataclasses.replace(
            cfg.stator, tilt_rad=(math.radians(deg),) * cfg.n_actuators))
        return mm.simulator_started_clear(c, strip_model=stepping.strip_model)

    sim = tilted(2.0)
    inc = stage_increments_deg(open_loop(sim, periods=6), 12.5)
    assert np.all(np.abs(inc[:2] - 90.0) > 45.0)
    assert np.all(np.abs(inc[2:] - 90.0) < 5.0)
    assert ch.steps_steadily(sim, 12.5)
    sim = tilted(7.0)
    inc = stage_increments_deg(open_loop(sim, periods=6), 12.5)
    assert np.sum(np.abs(inc[2:] - 90.0) > 45.0) >= 4
    assert not ch.steps_steadily(sim, 12.5)

def test_contact_is_unilateral_and_smooth_in_steady_pushing(stepping):
    tr = open_loop(stepping, periods=2)
    f = tr['contact_force_n']
    assert np.all(f >= 0.0)
    for k in range(4):
        on = f[:, k] > 0
        edges = np.flatnonzero(np.diff(on.astype(int)))
        for start, stop in zip(edges[0::2], edges[1::2]):
            seg = f[start + 21:stop - 20, k]     # steady pushing: away from impact/release
            if seg.size < 100:
                continue
            jump = np.abs(np.diff(seg)) / np.max(seg)
            # no chattering: the force changes smoothly but for the few steps where the
            # strip body meets a tooth corner (a new contact's impact, < 10 %)
            assert np.mean(jump > 0.01) < 0.01, (k, start)
            assert jump.max() < 0.1, (k, start, jump.max())


def _clear_of_the_rotor(config):
    """Return the config with its strips clamped 5 mm further out, clear of the rotor."""
    import dataclasses
    stator = dataclasses.replace(config.stator,
                                 clamp_radius_m=config.stator.clamp_radius_m + 5e-3)
    return dataclasses.replace(config, stator=stator)


def test_free_tip_follows_exact_arc_kinematics(stepping):
    sim = mm.MotorSimulator(_clear_of_the_rotor(stepping.config),
                            strip_model=stepping.strip_model)
    tr = open_loop(sim, periods=1)
    k = tr['curvature_1pm'][-1]
    pol = np.array(sim.config.stator.polarity)
    length = sim.config.actuator.geometry.length_m
    d = act.tip_deflection_from_curvature(pol * k, length)
    assert tr['contact_force_n'].max() == 0.0
    for i in range(4):
        # quasi-static at the end of the period (curvature changes slowly)
        assert tr['tip_deflection_m'][-1, i] == pytest.approx(d[i], abs=2e-3 * abs(d[i]) + 1e-7)


def test_step_and_run_agree_and_are_deterministic(stepping):
    drive = dr.OpenLoopDrive.from_config(stepping.config)
    u = drive.series(3000, DT)
    stepping.reset()
    tr = stepping.run(u)
    stepping.reset()
    for k in range(3000):
        st = stepping.step(DT, u[k])
    assert st.rotor_angle_rad == tr['rotor_angle_rad'][-1]
    np.testing.assert_array_equal(st.current_a, tr['current_a'][-1])
    np.testing.assert_array_equal(st.contact_force_n, tr['contact_force_n'][-1])
    stepping.reset()
    st2 = stepping.advance(DT, 3000, u[0])   # held input: a different, valid trajectory
    assert np.isfinite(st2.rotor_angle_rad)
    with pytest.raises(SimulationError, match='shape'):
        stepping.step(DT, [1.0, 2.0])
    with pytest.raises(SimulationError, match='finite'):
        stepping.step(DT, [math.nan, 0, 0, 0])
    with pytest.raises(SimulationError, match='dt_s'):
        stepping.step(0.5, [0, 0, 0, 0])


def test_visual_geometry(stepping):
    stepping.reset()
    stepping.advance(DT, 2000, [1.0, -1.0, -1.0, 1.0])
    strips = stepping.strip_triangles()
    assert len(strips) == 4 and all(s.ndim == 3 and s.shape[1:] == (3, 3) for s in strips)
    tips = stepping.tip_positions_m()
    for k, s in enumerate(strips):
        pts = s.reshape(-1, 3)
        # the drawn strip ends where the contact model has its tip
        dist = np.min(np.hypot(pts[:, 0] - tips[k, 0], pts[:, 1] - tips[k, 1]))
        assert dist < 2e-4
    rotor = stepping.rotor_triangles()
    assert rotor.shape[1:] == (3, 3)
    r = np.hypot(rotor[..., 0], rotor[..., 1])
    rg = stepping.config.rotor
    assert r.max() == pytest.approx(math.hypot(rg.tooth_tip_radius_m, rg.tooth_length_m / 2),
                                    rel=1e-6)
    assert r.min() == pytest.approx(rg.inner_radius_m, rel=1e-6)


def closed_loop(sim, t_end, target_rad=None, speed=None, load=0.0, **kw):
    sim.reset()
    sim.load_torque_nm = load
    drive = dr.ClosedLoopDrive.from_config(
        sim.config, 'position' if speed is None else 'velocity', **kw)
    enc = dr.Encoder(4096, velocity_filter_s=0.05)
    if speed is None:
        drive.set_position_target(target_rad)
    else:
        drive.set_velocity_target(speed)
    angles = []
    for _ in range(int(round(t_end / 0.01))):
        pos, vel = enc.read(sim.state.rotor_angle_rad, sim.time_s)
        st = sim.advance(DT, 10, drive.voltages(sim.time_s, pos, vel))
        angles.append(st.rotor_angle_rad)
    sim.load_torque_nm = 0.0
    return np.array(angles)


@pytest.mark.parametrize('target_deg', [45.0, 300.0])
def test_closed_loop_position_is_reached_and_held(stepping, target_deg):
    a = np.degrees(closed_loop(stepping, 50.0, math.radians(target_deg)))
    assert a[-1] == pytest.approx(target_deg, abs=1.5)
    assert np.ptp(a[-1000:]) < 0.5                # held over the last 10 s


@pytest.mark.slow            # (10 s here: load searches, open and closed loop)
def test_closed_loop_carries_what_the_best_open_loop_carries(stepping):
    # the baselines at the same U and Ts: eq (7)'s sine, the square wave of the same phases,
    # and the square wave with the second strip pair's phase moved by delta
    # (benchmarks/bench_closed_loop.py searches the whole circle per load). At 2e-7 N m
    # the sine and the plain square wave stall within a stage; the best fixed phase and the
    # closed loop both turn it. At 4e-7 the best fixed phase (+30 deg) still turns, the
    # closed loop does not: it buys position and speed control, not torque
    load = 2e-7
    cfg = stepping.config
    n = int(50.0 / DT)
    t = (np.arange(n) + 0.5) * DT
    phases = np.array(cfg.drive.phase_offsets_rad)
    second = np.cos(phases) < 0.0

    def stages(shape, delta):
        stepping.reset()
        stepping.load_torque_nm = load
        ph = np.where(second, phases + delta, phases)
        wave = np.sin(2 * np.pi * t[:, None] / cfg.drive.period_s + ph[None, :])
        u = cfg.drive.amplitude_v * (np.sign(wave) if shape == 'square' else wave)
        return stepping.run(u)['rotor_angle_rad'][-1] / cfg.stage_angle_rad

    assert stages('sine', 0.0) < 1.0
    assert stages('square', 0.0) < 1.0
    assert stages('square', math.radians(90.0)) > 7.5
    stepping.load_torque_nm = 0.0
    a = closed_loop(stepping, 50.0, math.radians(720.0), load=load)
    assert a[-1] / cfg.stage_angle_rad > 7.5
    load = 4e-7
    assert stages('square', math.radians(30.0)) > 7.5
    a = closed_loop(stepping, 50.0, math.radians(720.0), load=load)
    assert a[-1] / cfg.stage_angle_rad < 1.5
    assert stepping.deepest_penetration_m < 1e-6


@pytest.mark.parametrize('command', [0.2, 0.5])
def test_closed_loop_velocity_mode(stepping, command):
    a = closed_loop(stepping, 40.0, speed=command)
    speed = (a[-1] - a[1000]) / 30.0
    assert speed == pytest.approx(command, rel=0.02)
    # and never backwards (the strips fighting each other would turn the rotor back)
    assert np.max(np.maximum.accumulate(a) - a) < math.radians(0.5)
    drive = dr.ClosedLoopDrive.from_config(stepping.config, 'velocity',
                                           max_speed_radps=0.3)
    drive.set_velocity_target(5.0)
    drive.reset(0.0)
    drive.set_velocity_target(5.0)
    drive.voltages(0.0, 0.0)
    drive.voltages(2.0, 0.0)         # the reference moves at the clamp, 0.3 rad/s
    assert drive.target_rad == pytest.approx(0.6)


def test_drive_laws_units_and_limits():
    phases = (0.0, math.pi, math.pi, 0.0)
    d = dr.OpenLoopDrive(amplitude_v=3.0, period_s=12.5, phase_offsets_rad=phases,
                         max_voltage_v=2.5, ramp_s=2.0)
    u = d.voltages(1.0)
    assert np.all(np.abs(u) <= 2.5)
    np.testing.assert_allclose(u, np.clip(1.5 * np.sin(2 * np.pi / 12.5 + np.array(
        phases)), -2.5, 2.5))
    assert d.voltages(3.125).max() == 2.5 and d.saturated
    with pytest.raises(ConfigError, match='direction'):
        dr.OpenLoopDrive(1.0, 12.5, phases, 2.5, direction=2)
    enc = dr.Encoder(counts_per_rev=8, velocity_filter_s=0.05)
    assert enc.read(math.radians(44.0), 0.0)[0] == pytest.approx(math.radians(45.0))
    assert enc.read(math.radians(91.0), 1.0) == pytest.approx((math.radians(90.0),
                                                                math.radians(45.0) * 1.0))
    noisy = dr.Encoder(4096, 0.05, noise_counts=2.0, seed=3)
    again = dr.Encoder(4096, 0.05, noise_counts=2.0, seed=3)
    assert [noisy.count(1.0) for _ in range(5)] == [again.count(1.0) for _ in range(5)]


def test_coulomb_friction_sticks_below_and_slips_above_its_torque(tmp_path):
    import dataclasses
    cfg = mm.load_motor_config('paper_stepping')
    tc = 1e-7
    dyn = dataclasses.replace(cfg.rotor_dynamics, coulomb_friction_nm=tc)
    sim = mm.MotorSimulator(_clear_of_the_rotor(dataclasses.replace(cfg, rotor_dynamics=dyn)),
                            cache_dir=str(tmp_path))
    eps = dyn.coulomb_velocity_epsilon_radps
    b = dyn.viscous_friction_nms
    zero = np.zeros(4)
    # the load changes during the run: below the Coulomb torque the rotor only creeps
    # (regularised stick, |speed| < epsilon); above it, it slips at (load - tc) / b
    sim.load_torque_nm = 0.5 * tc
    st = sim.advance(DT, 2000, zero)
    assert abs(st.rotor_speed_radps) < eps
    sim.load_torque_nm = 3.0 * tc
    st = sim.advance(DT, 2000, zero)
    assert st.rotor_speed_radps == pytest.approx(-(3.0 * tc - tc) / b, rel=0.02)
    assert st.load_torque_nm == 3.0 * tc


def test_strip_centerlines_run_from_clamp_to_tip(stepping):
    stepping.reset()
    stepping.advance(DT, 3000, [1.0, -1.0, -1.0, 1.0])
    lines = stepping.strip_centerlines(13)
    assert lines.shape == (4, 13, 3)
    tips = stepping.tip_positions_m()
    clamp = stepping.config.stator.clamp_radius_m
    for k in range(4):
        assert np.hypot(*lines[k, 0, :2]) == pytest.approx(clamp, abs=1e-9)   # clamped root
        assert np.hypot(*(lines[k, -1, :2] - tips[k])) < 1e-6                 # the tip
        np.testing.assert_allclose(lines[k, :, 2], 0.0, atol=1e-9)           # mid-plane


def test_step_returns_independent_immutable_snapshots(stepping):
    stepping.reset()
    u = np.array([1.0, -1.0, -1.0, 1.0])
    first = stepping.step(DT, u)
    kept = first.current_a.copy()
    second = stepping.step(DT, u)
    np.testing.assert_array_equal(first.current_a, kept)        # not a view of the buffers
    assert second.time_s == pytest.approx(2 * DT) and first.time_s == pytest.approx(DT)
    assert not np.array_equal(first.polymer_voltage_v, second.polymer_voltage_v)
    np.testing.assert_array_equal(second.input_voltage_v, u)
    with pytest.raises(AttributeError):
        first.rotor_angle_rad = 1.0                              # immutable
    with pytest.raises(AttributeError):
        first.extra = 1.0
    with pytest.raises(ValueError):
        first.current_a[0] = 1.0                                 # read-only arrays
    import copy
    import pickle
    assert pickle.loads(pickle.dumps(second)) == second
    assert copy.copy(second) == second and copy.deepcopy(second) == second
    # odd inputs (read-only, strided) take the slow path: copied to a plain array
    ro = u.copy()
    ro.setflags(write=False)
    strided = np.repeat(u, 2)[::2]
    assert stepping.step(DT, ro).time_s == pytest.approx(3 * DT)
    assert stepping.step(DT, strided).time_s == pytest.approx(4 * DT)
    for bad_dt in ([DT], 'x', None, 0.02, -DT, math.nan):
        with pytest.raises(SimulationError, match='dt_s'):
            stepping.step(bad_dt, u)
    assert stepping.time_s == pytest.approx(4 * DT)
    second = stepping.state
    assert stepping.state == second and stepping.state != first
    # a state built by hand (conversions tests do) holds read-only copies
    arrays = {n: np.zeros(4) for n in ('input_voltage_v', 'current_a', 'polymer_voltage_v',
                                       'curvature_1pm', 'tip_deflection_m',
                                       'tip_velocity_mps', 'contact_force_n')}
    hand = mm.MotorState(0.0, 0.0, 0.0, 0.0, 0.0, **arrays)
    with pytest.raises(ValueError):
        hand.current_a[0] = 1.0
    assert set(hand.as_dict()) == {'time_s', 'rotor_angle_rad', 'rotor_speed_radps',
                                   'rotor_torque_nm', 'load_torque_nm', *arrays}
    # wrong input is refused before anything changes, on the fast path too
    before = stepping.state
    with pytest.raises(SimulationError, match='finite'):
        stepping.step(DT, np.array([np.nan, 0.0, 0.0, 0.0]))
    with pytest.raises(SimulationError, match='n_steps'):
        stepping.advance(DT, 0, u)
    assert stepping.state == before


def test_open_loop_phase_keeps_its_point_through_a_period_change():
    phase = dr.OpenLoopPhase(12.5, math.pi / 2)
    for t in (0.0, 1.0, 3.0):
        phase.advance(t)
    u_before = math.sin(2 * math.pi * phase.t_eff / phase.period_s)
    new = phase.with_period(25.0)
    assert math.sin(2 * math.pi * new.t_eff / new.period_s) == pytest.approx(u_before)
    # the clock carries over: the next second advances the new phase by one second
    assert new.advance(4.0) == pytest.approx(new.t_eff) and new.t_eff == pytest.approx(
        3.0 * 25.0 / 12.5 + 1.0)


def test_a_motor_needs_a_tooth(tmp_path):
    # n_teeth 0 used to pass the FEM's and the strip model's checks (>= 0) and fail later
    from motor_yaml import motor_yaml

    path = motor_yaml(tmp_path / 'motor.yaml',
                      lambda data: data['rotor'].__setitem__('n_teeth', 0))
    with pytest.raises(ConfigError, match='n_teeth'):
        mm.load_motor_config(path)
