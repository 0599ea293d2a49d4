"""The geometrically exact strip against references written here.

References of the tests' own: the Euler elastica (an inextensible rod of uniform bending
stiffness, scipy's ``solve_bvp``) with EI from the FEM's static tip compliance,
``L^3 / (3 c)``; the exact arc of a uniform curvature; the clamped-free Euler load
``pi^2 EI / (4 L^2)``; the FEM's own eigenfrequencies (its assembled matrices, scipy).
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp
from scipy.optimize import brentq

from ipmc_motor_ros.model import motor as mm
from ipmc_motor_ros.model.strip_statics import StripLoads, StripStatics


@pytest.fixture(scope='module')
def strip(tmp_path_factory):
    cfg = mm.load_motor_config('paper_stepping')
    sim = mm.MotorSimulator(cfg, cache_dir=str(tmp_path_factory.mktemp('cache')))
    length = cfg.actuator.geometry.length_m
    ei = length ** 3 / (3.0 * sim.strip_model.static_tip_compliance_m_per_n)
    return sim, StripStatics(sim.strip_model, sim.contact_stations_m), length, ei


def elastica(length, ei, fx=0.0, fy=0.0, follower=0.0, kappa0=0.0, guess=None):
    """Return the solve_bvp solution (x, y, theta, theta') of a clamped elastica.

    Tip force (fx, fy) fixed, plus ``follower`` along the tip normal (-sin, cos of the tip
    angle, a parameter of the problem); eigen-curvature kappa0 (no moment at the tip).
    """
    s = np.linspace(0.0, length, 400)

    def rhs(_s, z, p):
        th_l = p[0]
        gx = fx - follower * math.sin(th_l)
        gy = fy + follower * math.cos(th_l)
        return np.vstack([np.cos(z[2]), np.sin(z[2]), z[3],
                          (np.sin(z[2]) * gx - np.cos(z[2]) * gy) / ei])

    def bc(za, zb, p):
        return np.array([za[0], za[1], za[2], zb[3] - kappa0, zb[2] - p[0]])

    if guess is None:
        f = fy + follower
        th = kappa0 * s + f * (length * s - 0.5 * s ** 2) / ei
        guess = np.vstack([s, np.zeros_like(s), th, kappa0 + f * (length - s) / ei])
    sol = solve_bvp(rhs, bc, s, guess, p=[guess[2, -1]], tol=1e-8, max_nodes=200000)
    assert sol.success, sol.message
    return sol


def _tip_loads(stat, fixed=(0.0, 0.0), follower=0.0):
    n = stat.stations_m.size
    loads = StripLoads(np.zeros((n, 2)), np.zeros(n))
    loads.fixed[-1] = fixed
    loads.follower[-1] = follower
    return loads


@pytest.mark.parametrize('kind', ['fixed', 'follower'])
@pytest.mark.parametrize('share', [0.05, 0.15, 0.30, 0.45])
def test_tip_load_against_the_elastica(strip, kind, share):
    # the force that deflects the elastica's tip by `share` of L, then the model's tip under
    # the same force: within 1 % of that deflection (measured 0.02-0.21 %)
    _sim, stat, length, ei = strip

    def tip_y(f):
        sol = elastica(length, ei, fy=f if kind == 'fixed' else 0.0,
                       follower=f if kind == 'follower' else 0.0)
        return sol.sol(length)[1]

    force = brentq(lambda f: tip_y(f) - share * length, 1e-6, 2.2e-3 if kind == 'follower'
                   else 4e-3, xtol=1e-14)
    ref = elastica(length, ei, fy=force if kind == 'fixed' else 0.0,
                   follower=force if kind == 'follower' else 0.0).sol(length)[:2]
    loads = _tip_loads(stat, fixed=(0.0, force) if kind == 'fixed' else (0.0, 0.0),
                       follower=force if kind == 'follower' else 0.0)
    q = stat.solve(0.0, loads, increments=30)
    pos, tau, _ = stat.place(0.0, q)
    assert np.hypot(*(pos[-1] - ref)) < 0.01 * share * length
    # foreshortened as the elastica is: the tip comes in along the axis
    assert pos[-1][0] == pytest.approx(ref[0], abs=0.01 * share * length)
    assert pos[-1][0] < length * (1.0 - 0.4 * share ** 2)


@pytest.mark.parametrize('kappa', [0.5, 8.3, 27.0, 60.0, 100.0])
def test_uniform_eigen_curvature_gives_the_exact_arc(strip, kappa):
    # no load: the mid-line is the arc of curvature kappa at every point, to round-off;
    # eq 8 ends at 27 1/m, 60 1/m bends the strip through 2.2 rad, 100 1/m through 3.7
    # (more than pi: the tangent turn that the self-contact guard reports is kappa L)
    sim, _stat, length, _ei = strip
    s = np.linspace(0.0, length, 257)
    stat = StripStatics(sim.strip_model, s)
    pos, tau, nu = stat.place(kappa, stat.arc_state(kappa))
    exact = np.column_stack([np.sin(kappa * s), 1.0 - np.cos(kappa * s)]) / kappa
    np.testing.assert_allclose(pos, exact, rtol=0, atol=1e-13)
    np.testing.assert_allclose(tau, np.column_stack([np.cos(kappa * s), np.sin(kappa * s)]),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(nu, np.column_stack([-tau[:, 1], tau[:, 0]]), atol=1e-15)
    assert stat.turn_rad() == pytest.approx(kappa * length, rel=1e-9)


def test_the_simulated_strip_settles_into_the_exact_arc_at_dc(strip):
    # the motor itself, not the statics: -1 V held on strip 2 for 60 s (bending away from
    # the rotor, no contact); its mid-line comes to rest on the circle of its electrical
    # curvature (the circle through its ends and middle, the tests' own geometry)
    sim, _stat, _length, _ei = strip
    sim.reset()
    u = np.zeros((60000, sim.n_actuators))
    u[:, 1] = -1.0
    tr = sim.run(u)
    assert tr['contact_force_n'][:, 1].max() == 0.0
    assert abs(tr['tip_velocity_mps'][-1, 1]) < 1e-9                  # at rest
    line = sim.strip_centerlines(401)[1, :, :2]
    (ax, ay), (bx, by), (cx, cy) = line[0], line[200], line[-1]
    d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax ** 2 + ay ** 2) * (by - cy) + (bx ** 2 + by ** 2) * (cy - ay)
          + (cx ** 2 + cy ** 2) * (ay - by)) / d
    uy = ((ax ** 2 + ay ** 2) * (cx - bx) + (bx ** 2 + by ** 2) * (ax - cx)
          + (cx ** 2 + cy ** 2) * (bx - ax)) / d
    radius = math.hypot(ax - ux, ay - uy)
    assert np.abs(np.hypot(line[:, 0] - ux, line[:, 1] - uy) - radius).max() < 1e-9
    assert 1.0 / radius == pytest.approx(abs(sim.state.curvature_1pm[1]), rel=1e-9)
    assert abs(sim.state.curvature_1pm[1]) > 5.0                      # bent: R ~ 0.12 m


def test_mid_line_keeps_its_length_under_large_loads(strip):
    # an inextensible mid-line: the polyline through 2001 points of a strip bent by its
    # curvature and a tip force to 45 % of L is L less its chords' shortfall (below 1e-9 m
    # here); its tip never farther from the clamp than L
    sim, stat, length, _ei = strip
    s = np.linspace(0.0, length, 2001)
    line = StripStatics(sim.strip_model, s)
    for kappa, fixed, follower in ((8.3, (0.0, -1.9e-3), 0.0), (-8.3, (0.0, 0.0), 1.6e-3),
                                   (20.0, (-1e-3, 0.0), 0.0)):
        q = stat.solve(kappa, _tip_loads(stat, fixed=fixed, follower=follower),
                       increments=30)
        pos, _, _ = line.place(kappa, q)
        arc = float(np.sum(np.hypot(*np.diff(pos, axis=0).T)))
        assert arc == pytest.approx(length, abs=1e-9)
        assert np.hypot(*pos[-1]) <= length
        assert np.max(np.abs(pos[:, 1])) > 0.1 * length             # well bent


def test_buckles_at_the_euler_load(strip):
    # the straight strip under an axial tip load loses its stability at pi^2 EI / (4 L^2)
    _sim, stat, length, ei = strip
    euler = math.pi ** 2 * ei / (4.0 * length ** 2)
    assert stat.buckling_load_n() == pytest.approx(euler, rel=0.01)   # -0.5 % measured


@pytest.mark.parametrize('ratio', [1.1, 1.5])
def test_post_buckled_shape_against_the_elastica(strip, ratio):
    # past the buckling load, with a lateral tip force of 1 % of the axial one as the
    # imperfection: the model's tip against the elastica's (the imperfect post-buckled
    # branch), within 1 % of its lateral deflection, each at `ratio` times its own
    # buckling load (the FEM strip is not quite a uniform beam: its buckling load lies
    # 0.5 % below the Euler load of the EI its tip compliance gives, and near the
    # bifurcation the deflection grows as sqrt(ratio - 1))
    _sim, stat, length, ei = strip
    axial = ratio * math.pi ** 2 * ei / (4.0 * length ** 2)
    lateral = 0.01 * axial
    model_axial = ratio * stat.buckling_load_n()
    sol = elastica(length, ei, fy=lateral)            # the imperfect branch, followed up
    for f in np.linspace(0.0, axial, 80)[1:]:          # the axial load from 0
        sol = elastica(length, ei, fx=-f, fy=lateral, guess=sol.sol(np.linspace(0.0, length,
                                                                              400)))
    ref = sol.sol(length)[:2]
    assert ref[1] > 0.1 * length                                   # well buckled
    q = stat.solve(0.0, _tip_loads(stat, fixed=(-model_axial, 0.01 * model_axial)),
                   increments=60)
    tip = stat.place(0.0, q)[0][-1]
    assert np.hypot(*(tip - ref)) < 0.01 * ref[1]


def test_first_two_bending_modes_at_small_amplitude_are_the_fems(strip, tmp_path):
    # the strip released from a small deflection in one mode, undamped, stepped finely:
    # the frequency of its tip's motion (exact kinematics) is the FEM's eigenfrequency
    import dataclasses

    import scipy.sparse.linalg as spla

    from ipmc_motor_ros.model import fem

    sim, _stat, _length, _ei = strip
    cfg = sim.config
    # the FEM's own lowest eigenfrequencies (shift-invert on its assembled matrices)
    strip_fem = fem.assemble_strip(cfg.actuator.geometry, cfg.mechanics.material,
                                   cfg.mechanics.resolution)
    w2, vecs = spla.eigsh(strip_fem.kff, k=8, M=strip_fem.mff, sigma=0.0)
    mid = strip_fem.midline_functionals()[:, strip_fem.free]
    bending = [math.sqrt(w) / (2 * math.pi) for w, v in zip(w2, vecs.T)
               if np.max(np.abs(mid @ v)) > 0.1 * np.max(np.abs(v))]
    mech = dataclasses.replace(cfg.mechanics, damping_ratio=0.0)
    undamped = mm.MotorSimulator(dataclasses.replace(cfg, mechanics=mech),
                                 cache_dir=str(tmp_path))
    freqs = undamped.strip_model.modal_frequencies_hz
    for target in bending[:2]:
        m = int(np.argmin(np.abs(freqs - target)))
        undamped.reset()
        undamped._data.q[0, m] = 1e-7          # about 10 um at the tip
        dt = 1e-5
        n = int(round(4.0 / target / dt))
        y = undamped.run(np.zeros((n, 4)), dt)['tip_deflection_m'][:, 0]
        y = y - 0.5 * (y.max() + y.min())
        ups = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
        frac = ups - y[ups] / (y[ups + 1] - y[ups])
        measured = (len(frac) - 1) / ((frac[-1] - frac[0]) * dt)
        assert measured == pytest.approx(target, rel=2e-3)


def test_reported_surface_strain_is_half_the_thickness_times_the_curvature(strip):
    # the motor's largest electrode strain since reset against the tests' own: the
    # curvature of the circle through mid-line points 0.46 mm apart (the FEM's slope is
    # continuous but for jumps of 5e-5 rad at element edges, which a finer stencil would
    # read as curvature), sampled every 50 ms of the paper drive
    from ipmc_motor_ros.model import drive as dr

    sim, _stat, length, _ei = strip
    sim.reset()
    u = dr.OpenLoopDrive.from_config(sim.config).series(8000, 1e-3)
    hh = 0.5 * sim.config.actuator.geometry.thickness_m
    seen = 0.0
    for s in range(0, 8000, 50):
        sim.run(u[s:s + 50])
        line = sim.strip_centerlines(2001)[:, ::25, :2]
        a, b, c = line[:, :-2], line[:, 1:-1], line[:, 2:]
        cross = ((b - a)[..., 0] * (c - a)[..., 1] - (b - a)[..., 1] * (c - a)[..., 0])
        sides = (np.hypot(*np.moveaxis(b - a, -1, 0)) * np.hypot(*np.moveaxis(c - b, -1, 0))
                 * np.hypot(*np.moveaxis(c - a, -1, 0)))
        seen = max(seen, float(np.max(np.abs(2.0 * cross / sides))) * hh)
    assert seen > 5e-4                                       # bent: 8 1/m and more
    assert sim.peak_surface_strain == pytest.approx(seen, rel=0.03)
    assert sim.peak_surface_strain < sim.surface_strain_limit


def test_reported_turn_is_the_range_of_the_tangent(strip):
    # the motor's largest tangent turn since reset against the tests' own: the range of
    # the polyline's segment directions, sampled every 50 ms of the paper drive
    from ipmc_motor_ros.model import drive as dr

    sim, _stat, _length, _ei = strip
    sim.reset()
    u = dr.OpenLoopDrive.from_config(sim.config).series(8000, 1e-3)
    seen = 0.0
    for s in range(0, 8000, 50):
        sim.run(u[s:s + 50])
        d = np.diff(sim.strip_centerlines(2001)[:, :, :2], axis=1)
        theta = np.unwrap(np.arctan2(d[..., 1], d[..., 0]), axis=1)
        seen = max(seen, float(np.max(theta.max(axis=1) - theta.min(axis=1))))
    assert seen > 0.1                                        # bent: several degrees
    assert sim.peak_turn_rad == pytest.approx(seen, rel=0.01)
    assert sim.peak_turn_rad < mm.SELF_CONTACT_TURN_RAD


@pytest.mark.parametrize('tip_m', [2e-3, 11e-3])
@pytest.mark.parametrize('scheme, drift', [('midpoint', 1e-4), ('backward_euler', None)])
def test_undamped_strip_keeps_its_energy(strip, tmp_path, scheme, drift, tip_m):
    # strip 1 released from a 2 mm and an 11 mm (30 % of L) tip deflection (the stator 20
    # mm out: no contact), undamped, 10 s at the motor's 1 ms: with the midpoint rule the
    # FEM's energy (kinetic 1/2 |q'|^2 of the mass-normalised modes, strain 1/2 sum
    # omega^2 q^2) stays within 1e-4 of its start; backward Euler loses most of it (its
    # numerical damping, w dt / 2). (The exact mid-line maps the modal coordinates to
    # positions; the strip's energy is the FEM's modal one at every amplitude.)
    import dataclasses

    sim, _stat, _length, _ei = strip
    cfg = sim.config
    mech = dataclasses.replace(cfg.mechanics, damping_ratio=0.0, time_scheme=scheme)
    away = dataclasses.replace(cfg.stator, clamp_radius_m=cfg.stator.clamp_radius_m + 20e-3)
    free = mm.MotorSimulator(dataclasses.replace(cfg, mechanics=mech, stator=away),
                             cache_dir=str(tmp_path))
    w2 = free.strip_model.modal_stiffness
    q0 = free.strip_model.static_state(tip_force_n=-1.8e-4 * tip_m / 2e-3)[0, :w2.size]
    free._data.q[0] = q0
    first = free.run(np.zeros((1, 4)))
    assert first['tip_deflection_m'][0, 0] == pytest.approx(-tip_m, rel=0.05)
    energy = [0.5 * float(w2 @ q0 ** 2)]
    for _ in range(100):
        tr = free.run(np.zeros((100, 4)))
        q, qd = free.modal_coordinates[0], free._data.qd[0]
        energy.append(0.5 * float(qd @ qd + w2 @ q ** 2))
    assert np.all(tr['contact_force_n'] == 0.0) and free.energy().strip_work_j == 0.0
    change = np.abs(np.array(energy) / energy[0] - 1.0)
    if drift is not None:
        assert change.max() < drift
    else:
        assert energy[-1] < 0.1 * energy[0]
