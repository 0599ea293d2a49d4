"""Tests of the strip and rotor finite-element layer (ipmc_motor_ros.model.fem)."""

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from paper_model import GEOM, MAT, NU0, TABLE4_ROTOR

from ipmc_motor_ros.model import fem
from ipmc_motor_ros.model.errors import ConfigError


@pytest.fixture(scope='module')
def default_nu0():
    return fem.assemble_strip(GEOM, NU0, 'default')


@pytest.fixture(scope='module')
def default_nu03():
    return fem.assemble_strip(GEOM, MAT, 'default')


def test_the_shipped_parts_are_the_papers_tables():
    # Table 2 sample 1, Table 1's Ye, Table 4's ring: the paper's numbers
    assert GEOM.length_m == pytest.approx(37.0e-3)
    assert GEOM.width_m == pytest.approx(5.0e-3)
    assert GEOM.half_thickness_m == pytest.approx(90e-6)
    assert GEOM.second_moment_m4 == pytest.approx(2.0 / 3.0 * GEOM.width_m * 90e-6 ** 3)
    assert MAT.youngs_modulus_pa == pytest.approx(0.62e9)
    rotor = TABLE4_ROTOR
    assert (rotor.inner_diameter_m, rotor.outer_diameter_m, rotor.thickness_m) == \
        pytest.approx((80e-3, 84e-3, 7e-3))
    assert rotor.tooth_tip_radius_m == pytest.approx(42.75e-3)


@pytest.mark.parametrize('res', [fem.Resolution('hex2', 3, 2, 1), fem.Resolution('tet2', 2, 2, 1),
                                 fem.Resolution('tet1', 3, 2, 2)])
def test_vectorised_assembly_matches_skfem_forms(res):
    from skfem import Basis, BilinearForm, LinearForm
    from skfem.helpers import dot, sym_grad, trace
    from skfem.models.elasticity import linear_elasticity

    mesh = fem.strip_mesh(GEOM, res)
    basis = Basis(mesh, fem._element(res.element), intorder=res.quadrature_order)
    lam, mu, rho = 2.0, 3.0, 5.0
    k, m, f = fem.assemble_elasticity(basis, lam, mu, rho)
    k_ref = linear_elasticity(lam, mu).assemble(basis)
    m_ref = BilinearForm(lambda u, v, w: rho * dot(u, v)).assemble(basis)
    f_ref = LinearForm(lambda v, w: -w.x[2] * (lam * trace(sym_grad(v))
                                                + 2 * mu * sym_grad(v)[0, 0])).assemble(basis)
    assert abs(k - k_ref).max() <= 1e-12 * abs(k_ref).max()
    assert abs(m - m_ref).max() <= 1e-12 * abs(m_ref).max()
    assert np.abs(f - f_ref).max() <= 1e-12 * np.abs(f_ref).max()


@pytest.mark.parametrize('fixture', ['default_nu0', 'default_nu03'])
def test_eigen_curvature_reproduces_stress_free_arc(fixture, request):
    strip = request.getfixturevalue(fixture)
    k = 8.3  # 1/m, the actuator's steady curvature at 1 V
    u = strip.static_solution(curvature_1pm=k)
    x, w = strip.midline_deflection(u)
    exact = 0.5 * k * x ** 2
    tip = 0.5 * k * GEOM.length_m ** 2
    assert np.max(np.abs(w - exact)) <= 1e-3 * tip
    assert strip.tip_deflection(u) == pytest.approx(tip, rel=1e-3)
    # positive curvature bends the tip towards +z
    assert strip.tip_deflection(u) > 0


def test_tip_force_and_end_moment_match_euler_bernoulli(default_nu0):
    u_f = default_nu0.static_solution(tip_force_n=1e-4)
    u_m = default_nu0.static_solution(end_moment_nm=1e-6)
    eb_f = 1e-4 * fem.cantilever_tip_compliance_m_per_n(GEOM, NU0)
    eb_m = 1e-6 * fem.cantilever_tip_per_moment_m_per_nm(GEOM, NU0)
    assert default_nu0.tip_deflection(u_f) == pytest.approx(eb_f, rel=5e-3)
    assert default_nu0.tip_deflection(u_m) == pytest.approx(eb_m, rel=5e-3)


def test_first_bending_frequency_matches_cantilever(default_nu0):
    f1 = default_nu0.first_frequency_hz()
    analytic = fem.cantilever_first_frequency_hz(GEOM, NU0)
    assert f1 == pytest.approx(analytic, rel=0.02)
    assert 10.0 < analytic < 14.0  # about 11.8 Hz for sample 1 at 2000 kg/m^3


def test_quadratic_hex_convergence_rate():
    """Tip compliance error of Hex2 under x refinement, against a 4x finer mesh.

    In this thin strip (element length >> thickness) the transverse-shear constraint limits
    the bending rotation to the derivative of the quadratic deflection, i.e. piecewise
    constant curvature, so the compliance converges at order 2 (the energy-norm h^4 rate of
    smooth problems appears only for elements shorter than the thickness).
    """
    def compliance(nx):
        strip = fem.assemble_strip(GEOM, NU0, fem.Resolution('hex2', nx, 1, 1))
        return strip.tip_deflection(strip.static_solution(tip_force_n=1.0))

    ref = compliance(64)
    errors = [abs(compliance(nx) - ref) / ref for nx in (4, 8, 16)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert all(1.8 <= p <= 2.6 for p in orders), orders
    assert errors[-1] < 2e-3


def test_paper_p1_mesh_size_and_locking():
    stats = fem.mesh_stats(GEOM, 'paper')
    assert abs(stats['nodes'] - 578) <= 20 and abs(stats['elements'] - 1479) <= 20
    assert stats['dofs'] == 3 * stats['nodes']
    p1 = fem.assemble_strip(GEOM, NU0, 'paper')
    compliance = p1.tip_deflection(p1.static_solution(tip_force_n=1.0))
    ratio = fem.cantilever_tip_compliance_m_per_n(GEOM, NU0) / compliance
    assert ratio > 10.0  # linear tets lock: the paper-size mesh is tens of times too stiff


def test_mesh_stats_default():
    stats = fem.mesh_stats(GEOM, 'default')
    res = fem.RESOLUTIONS['default']
    nodes = (2 * res.nx + 1) * (2 * res.ny + 1) * (2 * res.nz + 1)
    assert stats['nodes'] == nodes
    assert stats['elements'] == res.nx * res.ny * res.nz
    assert stats['dofs'] == 3 * nodes
    assert stats['free_dofs'] == 3 * nodes - 3 * (2 * res.ny + 1) * (2 * res.nz + 1)


def test_tooth_section_closed_form_against_quadrature():
    from scipy.integrate import dblquad

    r, h, length = 4.0e-3, 1.5e-3, 2.0e-3
    area, polar = fem._tooth_section(r, h, length)
    a = 0.5 * length
    s0 = lambda t: math.sqrt(r * r - t * t)  # noqa: E731
    num_area, _ = dblquad(lambda s, t: 1.0, -a, a, s0, lambda t: r + h, epsabs=1e-16)
    num_polar, _ = dblquad(lambda s, t: s * s + t * t, -a, a, s0, lambda t: r + h,
                           epsabs=1e-20)
    assert area == pytest.approx(num_area, rel=1e-10)
    assert polar == pytest.approx(num_polar, rel=1e-10)


@pytest.mark.parametrize('geometry', [
    TABLE4_ROTOR,
    replace(TABLE4_ROTOR, inner_diameter_m=2e-3, outer_diameter_m=7e-3, tooth_height_m=1.5e-3,
            tooth_length_m=2e-3),
    replace(TABLE4_ROTOR, n_teeth=0),
])
def test_rotor_mass_and_inertia_from_mesh(geometry):
    mesh_props = fem.rotor_mass_properties(geometry)
    exact = fem.rotor_analytic_mass_properties(geometry)
    assert mesh_props.mass_kg == pytest.approx(exact.mass_kg, rel=0.01)
    assert mesh_props.polar_inertia_kg_m2 == pytest.approx(exact.polar_inertia_kg_m2, rel=0.01)
    assert mesh_props.stats['elements'] > 0
    # the transverse moments of an extruded body: Ixx + Iyy = Izz + 2 int rho z^2, and
    # int rho z^2 = m t^2 / 12 for a uniform thickness t (exact, whatever the section)
    ixx, iyy = mesh_props.transverse_inertia_kg_m2
    z2 = mesh_props.mass_kg * geometry.thickness_m ** 2 / 12.0
    assert ixx + iyy == pytest.approx(mesh_props.polar_inertia_kg_m2 + 2.0 * z2, rel=1e-9)
    if geometry.n_teeth == 0:       # a hollow cylinder: Ixx = Iyy = m (3 (a^2 + b^2) + t^2) / 12
        a, b = 0.5 * geometry.inner_diameter_m, 0.5 * geometry.outer_diameter_m
        m = exact.mass_kg
        assert ixx == pytest.approx(m * (3 * (a * a + b * b) + geometry.thickness_m ** 2)
                                    / 12.0, rel=0.01)
        assert iyy == pytest.approx(ixx, rel=1e-6)


def test_rotor_table4_values_and_mesh_orientation():
    from skfem import Basis, ElementHex1

    g = TABLE4_ROTOR
    exact = fem.rotor_analytic_mass_properties(g)
    ring = math.pi * (0.042 ** 2 - 0.040 ** 2) * 0.007 * 1200.0
    assert exact.mass_kg == pytest.approx(ring + 2 * 1200.0 * 0.007 * 2e-3 * 0.75e-3, rel=2e-3)
    assert 7.0e-6 < exact.polar_inertia_kg_m2 < 7.6e-6  # docs/model.md: about 7e-6 kg m^2
    mesh = fem.rotor_mesh(g)
    basis = Basis(mesh, ElementHex1(), intorder=2)
    assert basis.mapping.detDF(basis.X).min() > 0  # no inverted cells
    radius = np.hypot(mesh.p[0], mesh.p[1])
    assert radius.max() == pytest.approx(math.hypot(g.tooth_tip_radius_m, 1e-3), rel=1e-9)


def test_validation_errors():
    with pytest.raises(ConfigError):
        replace(GEOM, length_m=-1.0)
    with pytest.raises(ConfigError):
        replace(MAT, poisson_ratio=0.5)
    with pytest.raises(ConfigError):
        replace(TABLE4_ROTOR, inner_diameter_m=0.09)
    with pytest.raises(ConfigError):
        fem.Resolution('hex3', 4, 1, 1)
    with pytest.raises(ConfigError, match='allowed'):
        fem.get_resolution('nope')


def test_model_layer_imports_no_ros():
    code = ('import sys; import ipmc_motor_ros.model.fem, ipmc_motor_ros.model.reduced; '
            'bad = [m for m in sys.modules if m.split(".")[0] in '
            '("rclpy", "std_msgs", "geometry_msgs", "sensor_msgs")]; print(bad); '
            'sys.exit(1 if bad else 0)')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
