"""Whole-strip contact: the LCP solvers, the station compliance, corners, friction, energy.

References independent of ``model/contact.py`` and ``model/lcp.py``: brute-force
enumeration of the complementarity problem, hand solutions of one frictional contact, an
FEM static solve of the strip (``model/fem.py``) for the point compliance, and the polyline
against polygon geometry of ``geometry_check.py``.
"""

import dataclasses
import itertools
import math
import os
from pathlib import Path

import numpy as np
import pytest
from geometry_check import (
    deepest_penetration,
    deepest_strip_overlap,
    largest_stretch,
    self_clearance,
    strip_clearance,
    teeth_polygons,
)

from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model import fem, lcp
from ipmc_motor_ros.model import motor as mm
from ipmc_motor_ros.model.errors import ConfigError
from ipmc_motor_ros.model.faults import (
    ActuatorFault,
    CommandDelay,
    EncoderFault,
    Faults,
    FaultyEncoder,
)

DT = 1e-3


@pytest.fixture(scope='module')
def stepping(tmp_path_factory):
    cfg = mm.load_motor_config('paper_stepping')
    return mm.MotorSimulator(cfg, cache_dir=str(tmp_path_factory.mktemp('cache')))


# --------------------------------------------------------------------------- LCP


def _brute_force(m, q):
    """All solutions' w of the LCP by enumerating the complementary bases."""
    n = q.size
    for active in itertools.product((False, True), repeat=n):
        idx = [i for i in range(n) if active[i]]
        z = np.zeros(n)
        if idx:
            try:
                z[idx] = np.linalg.solve(m[np.ix_(idx, idx)], -q[idx])
            except np.linalg.LinAlgError:
                continue
        w = m @ z + q
        if z.min() >= -1e-10 and w.min() >= -1e-10:
            return z
    return None


def test_lemke_matches_enumeration_on_random_positive_definite_problems():
    rng = np.random.default_rng(1)
    for _ in range(200):
        n = int(rng.integers(1, 7))
        a = rng.normal(size=(n, n))
        m = a @ a.T + 1e-3 * np.eye(n)
        q = rng.normal(size=n)
        z, ok = lcp.lemke(m, q, 200)
        assert ok
        np.testing.assert_allclose(z, _brute_force(m, q), atol=1e-9)


def _coulomb_ok(w, g0, s0, mu, ln, lt, tol=1e-9):
    m = g0.size
    tol = tol * max(1.0, float(np.max(np.abs(ln))))
    r = w @ np.concatenate([ln, lt]) + np.concatenate([g0, s0])
    g, s = r[:m], r[m:]
    assert np.all(ln >= -tol) and np.all(g >= -tol) and np.all(np.abs(ln * g) < tol)
    assert np.all(np.abs(lt) <= mu * ln + tol)
    for i in range(m):
        if abs(s[i]) > tol:                       # slipping: full friction against the slip
            assert lt[i] == pytest.approx(-mu * ln[i] * np.sign(s[i]), abs=tol)


def test_frictional_lcp_satisfies_coulomb_on_random_problems():
    rng = np.random.default_rng(2)
    for _ in range(200):
        m = int(rng.integers(1, 5))
        a = rng.normal(size=(2 * m, 2 * m))
        w = 0.1 * a @ a.T + 1e-6 * np.eye(2 * m)
        g0, s0 = rng.normal(size=m), rng.normal(size=m)
        ln, lt, ok = lcp.friction_lcp(w, g0, s0, 0.3, m, 400)
        assert ok
        _coulomb_ok(w, g0, s0, 0.3, ln, lt)
        status = np.zeros(m, dtype=np.int64)
        ln2, lt2, ok2 = lcp.active_set(w, g0, s0, 0.3, m, status, 1e-12, 30)
        if ok2:                                    # the active-set path finds a valid one too
            _coulomb_ok(w, g0, s0, 0.3, ln2, lt2)



def test_a_problem_lemke_and_the_sweeps_alone_fail_is_solved_exactly():
    # a contact problem captured from a 1e-5 N m slam (14 contacts at the tips of two
    # strips, the Delassus matrix's condition number about 1e8): Lemke's method ends on a
    # secondary ray and 5,000 Gauss-Seidel sweeps leave 2 nm; the solve's chain must
    # still return forces that meet the Coulomb conditions, checked here on their own
    d = np.load(Path(__file__).parent / 'data' / 'slam_contact_lcp.npz')
    w, g0, s0, mu = d['w'], d['g'], d['s'], float(d['mu'])
    m = g0.size
    assert not lcp.friction_lcp(w, g0, s0, mu, m, 20000)[2]
    ln, lt = np.zeros(m), np.zeros(m)
    assert lcp.projected_gauss_seidel(w, g0, s0, mu, m, ln, lt, 5000) > 1e-9
    status = np.zeros(m, dtype=np.int64)
    ln, lt, path = lcp.solve_contacts(w, g0, s0, mu, m, status, 12, 2000, 250, 50000, 1e-9)
    assert path == lcp.BY_SWEEPS
    _coulomb_ok(w, g0, s0, mu, ln, lt, tol=1e-12)
    assert ln.max() > 0.0 and (g0 < 0).any()

def test_one_contact_sticks_below_and_slips_above_the_coulomb_bound():
    # one contact, decoupled normal and tangential compliance: closing a gap of -g0 takes
    # the normal force N = -g0 / wn; holding a free slip s0 takes the tangential force
    # T = -s0 / wt. By hand: it sticks while |T| <= mu N, else slips with lt = -mu N sign(s0).
    wn, wt, mu = 2.0, 0.5, 0.3
    w = np.diag([wn, wt])
    g0 = np.array([-1e-3])
    n_force = 1e-3 / wn
    for s0_value in (0.8 * mu * n_force * wt, 1.25 * mu * n_force * wt, -1.25 * mu * n_force * wt):
        s0 = np.array([s0_value])
        ln, lt, ok = lcp.friction_lcp(w, g0, s0, mu, 1, 100)
        assert ok and ln[0] == pytest.approx(n_force, rel=1e-12)
        if abs(s0_value / wt) <= mu * n_force:
            assert lt[0] == pytest.approx(-s0_value / wt, rel=1e-12)       # stick: no slip
        else:
            assert lt[0] == pytest.approx(-mu * n_force * np.sign(s0_value), rel=1e-12)
            slip = s0_value + wt * lt[0]
            assert np.sign(slip) == np.sign(s0_value)                      # it slides on


# --------------------------------------------------------------------------- compliance


def test_station_compliance_is_the_fem_static_point_compliance(stepping):
    # (the stations that can reach the rotor: the basis holds their static responses)
    sm = stepping.strip_model
    stations = mm.rotor_stations(stepping.config)
    rows = sm.midline_rows(stations)
    reduced = rows @ np.diag(1.0 / sm.modal_stiffness) @ rows.T
    cfg = stepping.config
    strip = fem.assemble_strip(cfg.actuator.geometry, cfg.mechanics.material,
                               cfg.mechanics.resolution)
    mid = strip.midline_functionals().toarray()
    loads = fem.midline_interpolation(strip.midline_stations(), stations) @ mid
    full = loads @ np.array([strip.solve_static(f) for f in loads]).T
    np.testing.assert_allclose(reduced, full, rtol=1e-5)
    # and it is a cantilever's: Euler-Bernoulli (plate effect and shear within 3 %)
    g, e = stepping.config.actuator.geometry, stepping.config.mechanics.material.youngs_modulus_pa
    ei = e * g.width_m * g.thickness_m ** 3 / 12
    a, b = np.minimum.outer(stations, stations), np.maximum.outer(stations, stations)
    beam = a ** 2 * (3 * b - a) / (6 * ei)
    np.testing.assert_allclose(full, beam, rtol=0.03)


def test_strip_pressed_by_a_tooth_corner_deflects_by_the_point_compliance(tmp_path):
    # No voltage: the strips are straight. A load torque turns the rotor backwards until a
    # tooth's top corner leans on the side of strips 1 and 3 between two contact stations;
    # at rest each strip's deflection at the contact is the FEM static compliance there
    # times the force on it, and the rotor's torque balance holds.
    cfg = mm.load_motor_config('paper_stepping')
    # strips 0.3 mm further in, so that a tooth meets the strip's side, not its end
    stator = dataclasses.replace(cfg.stator, clamp_radius_m=cfg.stator.clamp_radius_m - 3e-4)
    cfg = dataclasses.replace(cfg, stator=stator)
    sim = mm.MotorSimulator(cfg, cache_dir=str(tmp_path))
    load = 2e-8
    sim.load_torque_nm = load
    straight = sim.strip_centerlines(2001)
    # (the approach is exponential: lateral strip stiffness against the rotor's viscous
    # friction, time constant about 0.6 s)
    st = sim.advance(DT, 25000, np.zeros(4))
    assert abs(st.rotor_speed_radps) < 1e-9                      # at rest
    contacts = sim.contacts()
    assert sorted((c.strip, c.kind) for c in contacts) == [(0, 'corner'), (2, 'corner')]
    torque = sum(c.point_m[0] * c.force_n[1] - c.point_m[1] * c.force_n[0] for c in contacts)
    assert -torque == pytest.approx(load, rel=1e-6)               # on the rotor: - sum
    strip = fem.assemble_strip(cfg.actuator.geometry, cfg.mechanics.material,
                               cfg.mechanics.resolution)
    mid = strip.midline_functionals().toarray()
    bent = sim.strip_centerlines(2001)
    length = cfg.actuator.geometry.length_m
    s_grid = np.linspace(0.0, length, 2001)
    for k, _, _, x, f, _n in contacts:
        n_dir = np.array([straight[k, -1, 1] - straight[k, 0, 1],
                          -(straight[k, -1, 0] - straight[k, 0, 0])]) / length
        # the station nearest the contact point, along the strip
        s_c = s_grid[np.argmin(np.hypot(*(bent[k, :, :2] - x).T))]
        load_vec = fem.midline_interpolation(strip.midline_stations(), [s_c]) @ mid
        c_fem = float(load_vec[0] @ strip.solve_static(load_vec[0]))
        deflection = (bent[k] - straight[k])[:, :2] @ n_dir
        w_c = np.interp(s_c, s_grid, deflection)
        assert w_c == pytest.approx(c_fem * (f @ n_dir), rel=0.01)


def _elastica_tip(kappa0: float, force: np.ndarray, e0: np.ndarray, n0: np.ndarray,
                  length: float, ei: float) -> np.ndarray:
    """Return the tip of a clamped Euler elastica (large deflection), strip frame.

    Eigen-curvature ``kappa0``, a tip force (motor frame); the tip along e0 and along n0.
    """
    from scipy.integrate import solve_ivp
    fx, fy = force @ e0, force @ n0
    tip = np.array([math.sin(kappa0 * length), 1.0 - math.cos(kappa0 * length)]) / kappa0
    for _ in range(60):                             # the tip the load acts at, by iteration
        def rhs(s, z, tip=tip):
            x, y, th = z
            moment = (tip[0] - x) * fy - (tip[1] - y) * fx
            return [math.cos(th), math.sin(th), kappa0 + moment / ei]
        new = solve_ivp(rhs, (0.0, length), [0.0, 0.0, 0.0], rtol=1e-11, atol=1e-14).y[:2, -1]
        if np.max(np.abs(new - tip)) < 1e-13:
            break
        tip = new
    return tip


def test_strip_bent_onto_a_fixed_flank_against_the_elastica(tmp_path):
    # A strip bends under a DC voltage until its tip (a known station) presses on a tooth's
    # flank, the rotor held (viscous friction 1e3 N m s), no friction. Reference: the
    # Euler elastica of the same strip (eigen-curvature from the actuator, bending stiffness
    # from the FEM's static tip compliance, L^3 / (3 c)) under the contact force the model
    # found: its tip must be where the model's is. The model's strip is
    # geometrically exact (an inextensible mid-line whose tangent the FEM's slope turns), so
    # the two agree at any deflection: the error is the FEM's own (its stiffness is not
    # quite a uniform beam's), a constant share of the deflection the force causes, not
    # one that grows with it as a model linear about its arc would.
    base = mm.load_motor_config('paper_stepping')
    cfg = dataclasses.replace(
        base, stator=dataclasses.replace(base.stator,
                                         clamp_radius_m=base.stator.clamp_radius_m - 5e-4),
        contact=mm.ContactParams(friction_coefficient=0.0),
        rotor_dynamics=dataclasses.replace(base.rotor_dynamics, viscous_friction_nms=1e3,
                                           initial_angle_rad=0.0))
    length = cfg.actuator.geometry.length_m
    hh = 0.5 * cfg.actuator.geometry.thickness_m
    strip = fem.assemble_strip(cfg.actuator.geometry, cfg.mechanics.material,
                               cfg.mechanics.resolution)
    load_vec = fem.midline_interpolation(strip.midline_stations(), [length]) \
        @ strip.midline_functionals().toarray()
    ei = length ** 3 / (3.0 * float(load_vec[0] @ strip.solve_static(load_vec[0])))
    theta = cfg.stator.actuator_angles_rad[0]
    clamp = cfg.stator.clamp_radius_m * np.array([math.cos(theta), math.sin(theta)])
    ang = theta + math.pi + cfg.stator.tilt_rad[0]
    e0 = np.array([math.cos(ang), math.sin(ang)])
    n0 = np.array([e0[1], -e0[0]])
    sim = mm.MotorSimulator(cfg, cache_dir=str(tmp_path))
    results = []
    for volts in (0.35, 0.5):
        sim.reset()
        st = sim.advance(DT, 15000, np.array([volts, 0.0, 0.0, 0.0]))
        assert abs(st.rotor_angle_rad) < 1e-8                       # held
        (c,) = sim.contacts()
        assert (c.strip, c.kind, c.tooth) == (0, 'tooth', 0)
        tip = sim.strip_centerlines(2)[0, -1, :2]
        # the tip station on the flank: the flank's line through the contact point, normal
        # c.normal, lies one half-thickness from the tip's mid-line point
        assert (tip - c.point_m) @ c.normal == pytest.approx(hh, abs=1e-8)
        assert abs(c.force_n @ np.array([-c.normal[1], c.normal[0]])) < 1e-12   # mu = 0
        kappa0 = cfg.stator.polarity[0] * st.curvature_1pm[0]
        free = clamp + _elastica_tip(kappa0, np.zeros(2), e0, n0, length, ei) @ np.array([e0, n0])
        loaded = clamp + _elastica_tip(kappa0, c.force_n, e0, n0, length, ei) \
            @ np.array([e0, n0])
        moved = np.hypot(*(tip - free))                               # by the force
        results.append((moved, np.hypot(*(loaded - tip)) / moved))
    (d1, r1), (d2, r2) = results
    assert 0.2e-3 < d1 < d2 < 2e-3                                    # 0.3 and 1.1 mm
    for _moved, rel in results:
        assert rel < 1e-3                                             # 0.03 % here
    assert r2 / r1 < 1.5 < d2 / d1                                    # no growth with it


def test_compression_beyond_the_euler_load_is_reported():
    # the model reports the largest axial load a strip carried against the load a
    # clamped-free strut buckles under, pi^2 E I / (4 L^2) (2.7 mN for these strips): the
    # exact strip buckles there (test_strip_exact.py) and carries more bent, as in
    # paper_literal's jam (a tip pressed end-on between a flank and the ring)
    cfg = mm.load_motor_config('paper_literal')
    g = cfg.actuator.geometry
    ei = cfg.mechanics.material.youngs_modulus_pa * g.width_m * g.thickness_m ** 3 / 12
    literal = mm.MotorSimulator(cfg)
    assert literal.euler_load_n == pytest.approx(math.pi ** 2 * ei / (4 * g.length_m ** 2))
    drive = dr.OpenLoopDrive.from_config(cfg)
    literal.run(drive.series(int(2 * drive.period_s / DT), DT))
    assert literal.peak_compression_n > literal.euler_load_n
    stepping = mm.MotorSimulator(mm.load_motor_config('paper_stepping'))
    stepping.run(drive.series(int(2 * drive.period_s / DT), DT))
    assert 0.0 < stepping.peak_compression_n < 0.2 * stepping.euler_load_n


# --------------------------------------------------------------------------- corners


def test_tooth_corners_push_the_strip_body_normal_to_it(stepping):
    # In the paper's drive the pushing strip lies across a tooth's top corner: a contact of
    # the corner with the strip body between two stations.
    cfg = stepping.config
    stepping.reset()
    u = dr.OpenLoopDrive.from_config(cfg).series(13000, DT)
    hh = 0.5 * cfg.actuator.geometry.thickness_m
    mu = cfg.contact.friction_coefficient
    seen = 0
    for s in range(0, 13000, 20):
        stepping.run(u[s:s + 20])
        state = stepping.state
        corners = [c for p in teeth_polygons(cfg, state.rotor_angle_rad) for c in p[1:3]]
        lines = stepping.strip_centerlines(2001)[:, :, :2]
        for k, kind, _, x, f, _n in stepping.contacts():
            if kind != 'corner':
                continue
            seen += 1
            # the point is that corner (found at the step's predicted rotor angle)
            moved = abs(state.rotor_speed_radps) * DT * cfg.rotor.tooth_tip_radius_m * 1.5
            assert min(np.hypot(*(x - c)) for c in corners) <= moved + 1e-9
            # the contact normal runs from the corner to the nearest point of the mid-line
            # (at one half-thickness): the force's normal part pushes the strip off the
            # corner, its tangential part stays within the Coulomb bound
            # nearest point of the mid-line polyline (projected on its segments)
            a, b = lines[k][:-1], lines[k][1:]
            t = np.clip(np.einsum('ij,ij->i', x - a, b - a)
                        / np.einsum('ij,ij->i', b - a, b - a), 0.0, 1.0)
            foot = a + t[:, None] * (b - a)
            dist = np.hypot(*(foot - x).T)
            near = foot[np.argmin(dist)]
            assert dist.min() == pytest.approx(hh, abs=1e-6 + moved)
            normal = (near - x) / np.hypot(*(near - x))
            fn = f @ normal
            ft = f @ np.array([-normal[1], normal[0]])
            # (the normal here is the committed one; the solver's is the step's prediction)
            assert fn > 0.0 and abs(ft) <= mu * fn + 0.02 * np.hypot(*f)
    assert seen > 10
    assert deepest_penetration(stepping, 2001) < 1e-6


# --------------------------------------------------------------------------- friction


def test_contact_friction_is_bounded_and_dissipates(stepping):
    cfg = stepping.config
    mu = cfg.contact.friction_coefficient
    assert 0.0 < mu < 1.0
    stepping.reset()
    u = dr.OpenLoopDrive.from_config(cfg).series(12500, DT)
    sticking = slipping = 0
    for s in range(0, 12500, 50):
        stepping.run(u[s:s + 50])
        for c in stepping.contacts():
            # Coulomb: the force pushes (along the normal it was solved on) and its
            # tangential part is within mu times its normal part; on the cone's edge the
            # contact slips, inside it sticks
            fn = c.force_n @ c.normal
            ft = c.force_n @ np.array([-c.normal[1], c.normal[0]])
            assert fn > 0.0 and abs(ft) <= mu * fn * (1 + 1e-9) + 1e-15
            if abs(ft) >= mu * fn * (1 - 1e-9):
                slipping += 1
            else:
                sticking += 1
    # By hand: a tooth that moves a strip sideways can only be held (stick) by a force
    # nearly along the strip, since the strip's axial stiffness E A / s exceeds its
    # lateral stiffness near the tip, 3 E I / s^3, by 4 (s / t)^2 ~ 1e5 (s ~ 35 mm, t =
    # 180 um): far outside a 0.3 friction cone. So the pushing contacts slip, on the
    # cone's edge; stick is the exception (a contact that has just closed).
    assert slipping >= 0.9 * (slipping + sticking) and slipping > 100
    e = stepping.energy()
    assert e.contact_loss_j > 0.0
    # and without friction the contacts lose less (only the inelastic impacts)
    frictionless = dataclasses.replace(cfg, contact=mm.ContactParams(friction_coefficient=0.0))
    sim0 = mm.MotorSimulator(frictionless, strip_model=stepping.strip_model)
    sim0.run(u)
    e0 = sim0.energy()
    # (what is left without friction: the perfectly inelastic impacts, and a sliver below
    # zero from the linearised gaps of the position-level contact)
    assert abs(e0.contact_loss_j) < min(0.01 * e0.strip_work_j, 0.1 * e.contact_loss_j)
    for c in sim0.contacts():                        # no friction: along the normal only
        n, f = c.normal, c.force_n
        assert abs(n[0] * f[1] - n[1] * f[0]) <= 1e-12 * np.hypot(*f)


def test_energy_ledger_closes_with_friction_and_load(stepping):
    stepping.reset()
    stepping.load_torque_nm = 5e-8
    drive = dr.OpenLoopDrive.from_config(stepping.config)
    stepping.run(drive.series(int(12.5 / DT), DT))
    stepping.load_torque_nm = 0.0
    e = stepping.energy()
    electrical = e.electrical_stored_j + e.resistive_loss_j + e.leakage_loss_j
    assert e.electrical_input_j == pytest.approx(electrical, rel=1e-5)
    rotor = e.rotor_kinetic_j + e.friction_loss_j + e.load_work_j
    assert e.contact_work_j >= rotor * (1 - 1e-6)
    assert e.contact_work_j == pytest.approx(rotor, rel=1e-3)
    # the whole inequality: inputs (the electrical port and the strips' one-way work) cover
    # what is stored, dissipated in the circuit, at the contacts and in the rotor, and the
    # load's work
    total_in = e.electrical_input_j + e.strip_work_j
    total_out = (e.electrical_stored_j + e.rotor_kinetic_j + e.resistive_loss_j
                 + e.leakage_loss_j + e.contact_loss_j + e.friction_loss_j + e.load_work_j)
    assert total_in >= total_out - 1e-5 * e.electrical_input_j   # the circuit integration
    assert e.load_work_j > 0 and e.contact_loss_j > 0


def test_contact_stations_cover_what_can_reach_the_rotor_or_another_strip(stepping):
    cfg = stepping.config
    s = stepping.contact_stations_m
    length = cfg.actuator.geometry.length_m
    thick = cfg.actuator.geometry.thickness_m
    assert s[-1] == length
    rotor = mm.rotor_stations(cfg)
    assert np.all(np.isin(rotor, s))
    assert np.all(np.diff(rotor) <= mm.STATION_SPACING_M * (1 + 1e-12))
    # an inextensible strip's point at arc length s is at least |clamp| - s from the
    # centre: the rotor's stations start where that bound enters the rotor's reach
    reach = math.hypot(cfg.rotor.tooth_tip_radius_m, 0.5 * cfg.rotor.tooth_length_m) \
        + 0.5 * thick
    assert cfg.stator.clamp_radius_m - rotor[0] > reach
    # ... and two strips' points within s_k + s_l of each other's clamps: the stations
    # start below the nearest clamps' distance less L
    ang = np.asarray(cfg.stator.actuator_angles_rad)
    clamps = cfg.stator.clamp_radius_m * np.column_stack([np.cos(ang), np.sin(ang)])
    nearest = min(np.hypot(*(a - b)) for i, a in enumerate(clamps) for b in clamps[i + 1:])
    assert s[0] < nearest - length - thick
    stepping.reset()
    stepping.run(dr.OpenLoopDrive.from_config(cfg).series(12500, DT))
    assert stepping.contact_stats['region_exits'] == 0


# --------------------------------------------------------------------------- invariant

# (config, overrides): the paper's drive, the step-loss regimes of the old tip-only model
# (loads up to stall, low and high voltage, short periods, heavy friction, other tilts),
# frictionless and high-friction contact, and the Table 4 ring; loads of +-1e-5 N m (200
# times the pull-out torque), 0.5-2.5 V, Ts 4-25 s, the square wave at 2.5 V with the
# pairs 90 deg apart (strips pressed on each other), a fault of every kind.
REGIMES = [
    ('paper_stepping', {}),
    ('paper_stepping', {'load': 1e-5}),
    ('paper_stepping', {'load': -1e-5}),
    ('paper_stepping', {'amplitude_v': 0.5}),
    ('paper_stepping', {'period_s': 4.0}),
    ('paper_stepping', {'period_s': 25.0}),
    ('paper_stepping', {'square': True, 'amplitude_v': 2.5, 'pair': 0.5 * math.pi}),
    ('paper_stepping', {'square': True, 'amplitude_v': 2.5, 'pair': -0.5 * math.pi}),
    ('paper_stepping', {'faults': 'open'}),
    ('paper_stepping', {'faults': 'short'}),
    ('paper_stepping', {'faults': 'stuck'}),
    ('paper_stepping', {'faults': 'weak'}),
    ('paper_stepping', {'faults': 'drying'}),
    ('paper_literal', {'amplitude_v': 2.5}),
    ('paper_stepping', {'square': True}),
    ('paper_stepping', {'square': True, 'load': 1e-7}),
    ('paper_stepping', {'load': 3e-8}),
    ('paper_stepping', {'load': 1e-7}),
    ('paper_stepping', {'load': 1e-6}),                     # beyond stall
    ('paper_stepping', {'load': -1e-7}),                    # a load that helps
    ('paper_stepping', {'amplitude_v': 0.9}),
    ('paper_stepping', {'amplitude_v': 2.0}),
    ('paper_stepping', {'amplitude_v': 2.5}),
    ('paper_stepping', {'period_s': 5.0}),
    ('paper_stepping', {'period_s': 10.0}),
    ('paper_stepping', {'viscous': 1.6e-6}),
    ('paper_stepping', {'viscous': 1e-5}),
    ('paper_stepping', {'tilt_deg': 4.5}),
    ('paper_stepping', {'tilt_deg': 6.5}),
    ('paper_stepping', {'mu': 0.0}),
    ('paper_stepping', {'mu': 0.8}),
    ('paper_stepping', {'direction': -1}),
    ('paper_literal', {}),
    ('paper_literal', {'load': 1e-4}),
    ('paper_stepping', {'load': -1e-6}),                    # assisting: a body between stations
    ('paper_stepping', {'load': -2e-6}),                    # against a tooth top
    ('paper_literal', {'load': 1e-5}),
    ('paper_literal', {'load': -1e-5}),
    ('paper_literal', {'amplitude_v': 0.5}),
    ('paper_literal', {'period_s': 4.0}),
    ('paper_literal', {'period_s': 25.0}),
    ('paper_literal', {'amplitude_v': 2.5, 'faults': 'short'}),
]


#: The suite runs one regime of each kind, the hardest of it (steady stepping, a slam of
#: 200 times the pull-out torque, strips pressed on each other, a fault, the Table 4 ring
#: slammed, the largest tilt, no friction, the fastest drive); the whole sweep (REGIMES)
#: runs with IPMC_CONTACT_SWEEP=all: ``python benchmarks/contact_sweep.py``.
SUITE_REGIMES = [
    ('paper_stepping', {}),
    ('paper_stepping', {'load': 1e-5}),
    ('paper_stepping', {'square': True, 'amplitude_v': 2.5, 'pair': 0.5 * math.pi}),
    ('paper_stepping', {'faults': 'short'}),
    ('paper_literal', {'load': 1e-4}),
    ('paper_stepping', {'tilt_deg': 6.5}),
    ('paper_stepping', {'mu': 0.0}),
    ('paper_stepping', {'period_s': 4.0}),
]
SWEEP = os.environ.get('IPMC_CONTACT_SWEEP') == 'all'
SWEPT = REGIMES if SWEEP else SUITE_REGIMES


def _variant(name, over, strip_model=None):
    cfg = mm.load_motor_config(name)
    if 'viscous' in over:
        cfg = dataclasses.replace(cfg, rotor_dynamics=dataclasses.replace(
            cfg.rotor_dynamics, viscous_friction_nms=over['viscous']))
    if 'tilt_deg' in over:
        cfg = dataclasses.replace(cfg, stator=dataclasses.replace(
            cfg.stator, tilt_rad=(math.radians(over['tilt_deg']),) * cfg.n_actuators))
        # another tilt moves the handoff position: start from the nearest angle at which
        # the straight strips are clear of the teeth (the simulator refuses any other)
        for step_deg in [0] + [sign * k for k in range(1, 60) for sign in (1, -1)]:
            dyn = dataclasses.replace(cfg.rotor_dynamics, initial_angle_rad=(
                cfg.rotor_dynamics.initial_angle_rad + math.radians(step_deg)))
            try:
                mm.MotorSimulator(dataclasses.replace(cfg, rotor_dynamics=dyn),
                                  strip_model=strip_model)
            except ConfigError:
                continue
            cfg = dataclasses.replace(cfg, rotor_dynamics=dyn)
            break
    if 'mu' in over:
        cfg = dataclasses.replace(cfg, contact=mm.ContactParams(friction_coefficient=over['mu']))
    return cfg


@pytest.mark.slow
@pytest.mark.parametrize('name,over', SWEPT, ids=[f'{n}-{o}' for n, o in SWEPT])
def test_no_penetration_in_any_regime(stepping, tmp_path, name, over):
    shared = stepping.strip_model if name == 'paper_stepping' else None
    cfg = _variant(name, over, shared)
    sim = mm.MotorSimulator(cfg, cache_dir=str(tmp_path), strip_model=shared)
    sim.load_torque_nm = over.get('load', 0.0)
    kw = {k: over[k] for k in ('amplitude_v', 'period_s', 'direction') if k in over}
    if 'pair' in over:
        kw['phase_offsets_rad'] = np.asarray(cfg.drive.phase_offsets_rad) \
            + np.array([0.0, over['pair'], 0.0, over['pair']])
    drive = dr.OpenLoopDrive.from_config(cfg, **kw)
    n = int(round(2 * drive.period_s / DT))
    u = drive.series(n, DT)
    if over.get('square'):
        u = drive.amplitude_v * np.sign(u)
    if 'faults' in over:
        sim.set_faults(FAULTS[over['faults']])
    worst = overlap = stretch = 0.0
    self_gap = np.inf
    thick = cfg.actuator.geometry.thickness_m
    for s in range(0, n, 100):                      # independent check every 0.1 s
        sim.run(u[s:s + 100])
        worst = max(worst, deepest_penetration(sim, 800))
        overlap = max(overlap, deepest_strip_overlap(sim))
        stretch = max(stretch, largest_stretch(sim))
        self_gap = min(self_gap, self_clearance(sim, 4 * thick))
    assert worst < 1e-6                             # strip into rotor
    assert overlap < 1e-6                           # strip into strip
    assert stretch < 1e-5                           # the length of each strip kept
    assert self_gap > thick                         # no strip touches itself
    assert sim.peak_turn_rad < mm.SELF_CONTACT_TURN_RAD
    assert sim.deepest_penetration_m < 1e-6         # the model's own, every step ...
    assert worst <= sim.deepest_penetration_m + 1e-8   # ... and no less than the truth
    assert sim.contact_stats['solver_failures'] == 0
    assert sim.contact_stats['region_exits'] == 0
    # and the linearised solve held it alone: the push-out safety net never acted, except
    # once in the slam of a 1e-4 N m load on the Table 4 ring
    stats = sim.contact_stats
    # (at +-1e-5 N m, 200 times the pull-out torque, the rotor is driven through the strips
    # at 7 rad/s and the push-out acts in 14 % of the steps; strips pressed on each other
    # need it in 0.4 %: the arcs' bulge, which the gap between them takes, changes in the
    # step, and the solve holds it as it was)
    slam = abs(over.get('load', 0.0)) >= 1e-5
    share = 0.2 if slam else 0.01 if 'pair' in over else 1e-3
    violent = slam or 'pair' in over or (name == 'paper_literal' and 'load' in over) \
        or abs(over.get('load', 0.0)) >= 2e-6
    assert stats['projections'] <= (share * stats['steps'] if violent else 0)


FAULTS = {
    'open': Faults(actuators=(ActuatorFault(open_circuit=True),)),
    'short': Faults(actuators=(ActuatorFault(), ActuatorFault(short_circuit=True))),
    'stuck': Faults(actuators=(ActuatorFault(), ActuatorFault(), ActuatorFault(stuck=True))),
    'weak': Faults(actuators=(ActuatorFault(resistance_factor=50.0),) * 4),
    'drying': Faults(actuators=(ActuatorFault(dehydration_rate_per_s=0.05),) * 4),
}


@pytest.mark.slow
@pytest.mark.parametrize('command,load,volts,fault', [
    ('position', 3e-7, 1.0, None), ('position', 5e-7, 1.0, None),
    ('position', 0.0, 2.5, 'frozen'), ('velocity', 0.0, 2.5, 'noise'),
    ('position', 0.0, 2.5, 'delay'),
    *([('position', 1e-7, 1.0, None), ('velocity', 1e-7, 1.0, None),
       ('position', 0.0, 2.5, None), ('velocity', 0.0, 2.5, None),
       ('position', 3e-7, 2.5, None)] if SWEEP else [])])
def test_no_penetration_in_closed_loop(stepping, command, load, volts, fault):
    # loads up to and beyond the closed loop's stall (it turns 3e-7 N m, not 5e-7), the
    # loop at its voltage limit (2.5 V: there it crossed strips 1 and 4 before they met),
    # and there with a frozen encoder from 5 s, 20 counts of extra noise, a 3 s delay
    sim = stepping
    sim.reset()
    sim.load_torque_nm = load
    drive = dr.ClosedLoopDrive.from_config(sim.config, command, amplitude_v=volts)
    if command == 'position':
        drive.set_position_target(math.radians(450.0))
    else:
        drive.set_velocity_target(0.5)
    enc = FaultyEncoder(dr.Encoder(4096, velocity_filter_s=0.05),
                        EncoderFault(extra_noise_counts=20.0 if fault == 'noise' else 0.0))
    path = CommandDelay(3.0 if fault == 'delay' else 0.0, np.zeros(sim.n_actuators))
    worst = overlap = stretch = 0.0
    for i in range(3000):                           # 30 s
        if fault == 'frozen' and i == 500:
            enc.set_fault(EncoderFault(frozen=True))
        pos, vel = enc.read(sim.state.rotor_angle_rad, sim.time_s)
        path.send(sim.time_s, drive.voltages(sim.time_s, pos, vel))
        sim.advance(DT, 10, np.asarray(path.at(sim.time_s), dtype=float))
        if i % 10 == 0:
            worst = max(worst, deepest_penetration(sim, 800))
            overlap = max(overlap, deepest_strip_overlap(sim))
            stretch = max(stretch, largest_stretch(sim))
    sim.load_torque_nm = 0.0
    assert worst < 1e-6 and sim.deepest_penetration_m < 1e-6
    assert overlap < 1e-6 and stretch < 1e-5
    assert sim.contact_stats['solver_failures'] == 0


def test_a_start_inside_the_rotor_is_refused(stepping):
    cfg = stepping.config
    tilted = dataclasses.replace(cfg, stator=dataclasses.replace(
        cfg.stator, tilt_rad=(math.radians(4.5),) * cfg.n_actuators))
    with pytest.raises(ConfigError, match='reach .* um into the rotor'):
        mm.MotorSimulator(tilted, strip_model=stepping.strip_model)


def test_characterisation_refuses_a_run_whose_contact_went_wrong(stepping):
    from ipmc_motor_ros.model import characterize as ch
    from ipmc_motor_ros.model.errors import SimulationError
    ch.run_open_loop(stepping, 12.5, periods=1)          # a good run passes
    stepping._data.st[0]['deepest_penetration_m'] = 2 * mm.PENETRATION_LIMIT_M   # as if it went in
    with pytest.raises(SimulationError, match='no data point'):
        ch.check_contact(stepping, 'Ts = 12.5 s')
    stepping.reset()


@pytest.mark.parametrize('mu,steps', [(0.0, True), (0.6, True), (0.8, False)])
def test_stepping_holds_up_to_a_friction_coefficient_of_0_6(stepping, mu, steps):
    # the shipped 0.3 is an assumption; the README states this sensitivity
    cfg = dataclasses.replace(stepping.config,
                              contact=mm.ContactParams(friction_coefficient=mu))
    sim = mm.MotorSimulator(cfg, strip_model=stepping.strip_model)
    tr = sim.run(dr.OpenLoopDrive.from_config(cfg).series(int(4 * 12.5 / DT), DT))
    per = int(round(6.25 / DT))
    inc = np.diff(np.concatenate([[0.0], np.degrees(tr['rotor_angle_rad'][per - 1::per])]))
    assert bool(np.all(np.abs(inc - 90.0) < 5.0)) == steps, inc


# --------------------------------------------------------------------------- strip on strip


@pytest.mark.slow
def test_strips_pressed_on_each_other_touch_and_push_back(stepping):
    # the square wave at 2.5 V with the pairs 90 deg apart drives neighbouring strips into
    # each other: they touch (the tests' own distance of their mid-lines is the thickness,
    # to 1 um), never overlap, and push each other apart (the force on one along the
    # normal from the other into it, as the tests' own nearest points see it); the
    # contacts' energy is lost, not made
    cfg = stepping.config
    stepping.reset()
    kw = {'amplitude_v': 2.5, 'phase_offsets_rad': np.asarray(cfg.drive.phase_offsets_rad)
          + np.array([0.0, 0.5 * math.pi, 0.0, 0.5 * math.pi])}
    drive = dr.OpenLoopDrive.from_config(cfg, **kw)
    u = 2.5 * np.sign(drive.series(25000, DT))
    touching = 0
    for s in range(0, 25000, 50):
        stepping.run(u[s:s + 50])
        pairs = [c for c in stepping.contacts() if c.kind == 'strip']
        if not pairs:
            continue
        assert abs(strip_clearance(stepping)) < 1e-6            # touching, no overlap
        d = stepping._data
        for c in range(int(d.n_contacts[0])):
            k, other = int(d.contacts.c_k[c]), int(d.contacts.c_l[c])
            if other < 0 or not np.any(d.contacts.c_f[c]):
                continue
            f = d.contacts.c_f[c]
            normal = d.contacts.c_n[c]
            assert f @ normal > 0.0                           # a push, not a pull
            # from strip k's points towards strip `other`'s: the normal points into k
            lines = stepping.strip_centerlines(501)[:, :, :2]    # (points 40 um apart)
            gap = lines[k][None, :, :] - lines[other][:, None, :]
            near = np.unravel_index(np.argmin(np.hypot(gap[..., 0], gap[..., 1])),
                                    gap.shape[:2])
            assert gap[near] @ normal > 0.0
            touching += 1
    assert touching > 20
    e = stepping.energy()
    assert e.contact_loss_j > 0.0
    assert e.strip_work_j == pytest.approx(e.contact_work_j + e.contact_loss_j, rel=1e-9)
