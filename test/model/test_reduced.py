"""Tests of the real-time strip model (ipmc_motor_ros.model.reduced)."""

import warnings
from dataclasses import replace

import numpy as np
import pytest
from paper_model import GEOM, MAT, MECH, NU0

from ipmc_motor_ros.model import fem, reduced
from ipmc_motor_ros.model.config import config_dir
from ipmc_motor_ros.model.errors import ConfigError, SimulationError

DT = 1e-3


def strip_model(**kw):
    """Return the shipped mechanics (mechanics.yaml) on the Table 2 strip, overridden."""
    kw.setdefault('cache_dir', None)
    return reduced.StripModel.from_params(GEOM, MECH, **kw)


@pytest.fixture(scope='module')
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp('strip_cache')


@pytest.fixture(scope='module')
def red(cache_dir):
    return strip_model(resolution='default', cache_dir=cache_dir)


@pytest.fixture(scope='module')
def full():
    return strip_model(resolution='default', mode='full')


def run_transient(model, n_steps=300, dt=DT):
    """Step in curvature at step 1, step in tip force at step 100; 4 strips, mixed inputs."""
    k_scale = np.array([1.0, 0.5, -1.0, 0.0])
    f_scale = np.array([1.0, 0.0, -0.5, -1.0])
    state = model.new_state(4)
    tips = []
    for i in range(n_steps):
        k = 8.3 * k_scale * (i >= 1)
        force = -2e-4 * f_scale * (i >= 100)
        tip_free, compliance = model.begin_step(state, dt, k)
        state = model.end_step(state, dt, k, force)
        tip = model.tip_deflection(state)
        np.testing.assert_allclose(tip, tip_free + compliance * force, rtol=1e-9, atol=1e-15)
        tips.append(tip)
    return np.array(tips), state


def test_static_response_identical_to_full(red, full):
    assert red.static_tip_compliance_m_per_n == pytest.approx(
        full.static_tip_compliance_m_per_n, rel=1e-10)
    assert red.static_tip_per_curvature_m == pytest.approx(
        full.static_tip_per_curvature_m, rel=1e-10)
    assert red.static_tip_per_curvature_m == pytest.approx(0.5 * GEOM.length_m ** 2, rel=1e-3)
    for k, force in [(8.3, 0.0), (0.0, 3e-4), (-5.0, 1e-4)]:
        s_red = red.static_state(k, force)
        s_full = full.static_state(k, force)
        # identical up to round-off: K of the 180 um strip is ill-conditioned (the two
        # routes, Galerkin in the basis and direct solve, differ by ~2e-7 relative)
        assert red.tip_deflection(s_red) == pytest.approx(full.tip_deflection(s_full), rel=1e-6)
        v_red = red.surface_vertices(s_red[0])
        v_full = full.surface_vertices(s_full[0])
        disp = np.abs(v_full - full.surface_vertices(full.new_state(1)[0])).max()
        assert np.abs(v_red - v_full).max() <= 1e-6 * disp


def test_transient_reduced_matches_full(red, full):
    tips_red, _ = run_transient(red)
    tips_full, _ = run_transient(full)
    peak = np.abs(tips_full).max(axis=0)
    err = np.abs(tips_red - tips_full).max(axis=0)
    assert np.all(peak > 0)
    assert np.all(err <= 5e-3 * peak), err / peak


def test_steps_converge_to_static(red):
    state = red.new_state(2)
    k = np.array([8.3, -2.0])
    force = np.array([0.0, 1e-4])
    for _ in range(3000):
        state = red.end_step(state, DT, k, force)
    static = red.static_state(k, force, n_strips=2)
    np.testing.assert_allclose(red.tip_deflection(state), red.tip_deflection(static),
                               rtol=1e-6)


def test_discrete_system_contract(red):
    system = red.discrete_system(DT)
    n = red.n_state
    assert system.a.shape == (n, n) and system.b_curvature.shape == (n,)
    assert system.b_force.shape == (n,) and system.c_tip.shape == (n,)
    rng = np.random.default_rng(3)
    state = rng.normal(size=(3, n)) * 1e-5
    k, force = np.array([1.0, -2.0, 0.5]), np.array([0.0, 1e-4, -1e-4])
    expect = state @ system.a.T + np.outer(k, system.b_curvature) \
        + np.outer(force, system.b_force)
    np.testing.assert_allclose(red.end_step(state, DT, k, force), expect, rtol=1e-12,
                               atol=1e-20)
    tip_free, compliance = red.begin_step(state, DT, k)
    assert compliance == pytest.approx(system.c_tip @ system.b_force)
    assert compliance == pytest.approx(system.tip_compliance_m_per_n)
    # a step is stiffer than the static strip (inertia), but positive
    assert 0 < compliance < red.static_tip_compliance_m_per_n
    np.testing.assert_allclose(tip_free, (state @ system.a.T + np.outer(k, system.b_curvature))
                               @ system.c_tip, rtol=1e-12, atol=1e-20)


@pytest.mark.parametrize('dt', [1e-5, 1e-4, 1e-3, 1e-2, 1e-1])
def test_scheme_is_stable_and_dissipative(red, dt):
    radius = np.abs(np.linalg.eigvals(red.discrete_system(dt).a)).max()
    assert radius < 1.0


def test_first_frequency_and_stats(red, full):
    assert red.first_frequency_hz == pytest.approx(full.first_frequency_hz, rel=1e-8)
    assert red.mesh_stats == full.mesh_stats
    assert red.mesh_stats['dofs'] == fem.mesh_stats(GEOM, 'default')['dofs']
    assert red.n_dofs == red.n_modes + 2 and full.n_dofs == red.mesh_stats['free_dofs']


def test_surface_vertices(red, full):
    for model in (red, full):
        rest = model.surface_vertices(model.new_state(1)[0])
        assert rest.shape[1] == 3
        assert rest[:, 0].min() == pytest.approx(0.0, abs=1e-12)
        assert rest[:, 0].max() == pytest.approx(GEOM.length_m)
        assert np.abs(rest[:, 2]).max() == pytest.approx(GEOM.half_thickness_m)
        faces = model.surface_faces
        assert faces.min() == 0 and faces.max() == rest.shape[0] - 1
        bent = model.surface_vertices(model.static_state(8.3)[0])
        tip = bent[np.isclose(rest[:, 0], GEOM.length_m)]
        assert tip[:, 2].mean() == pytest.approx(0.5 * 8.3 * GEOM.length_m ** 2, rel=2e-3)


def test_bad_inputs(red, full):
    with pytest.raises(SimulationError):
        red.begin_step(np.zeros((2, 3)), DT, 0.0)
    with pytest.raises(SimulationError):
        red.end_step(red.new_state(1), 0.0, 0.0, 0.0)
    with pytest.raises(SimulationError):
        red.end_step(red.new_state(1), DT, np.nan, 0.0)
    with pytest.raises(SimulationError):
        full.discrete_system(DT)
    with pytest.raises(ConfigError):
        strip_model(mode='fast')
    with pytest.raises(ConfigError):
        strip_model(resolution='huge')


def _coarse(cache_dir):
    return strip_model(resolution='coarse', n_modes=3, cache_dir=cache_dir)


def test_cache_roundtrip(tmp_path):
    first = _coarse(tmp_path)
    assert not first.loaded_from_cache and first.cache_path.is_file()
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        second = _coarse(tmp_path)
    assert second.loaded_from_cache
    np.testing.assert_array_equal(first.discrete_system(DT).a, second.discrete_system(DT).a)
    assert second.static_tip_compliance_m_per_n == first.static_tip_compliance_m_per_n
    # a different material is a different key and file
    other = reduced.StripModel(GEOM, NU0, resolution='coarse', n_modes=3,
                               damping_ratio=MECH.damping_ratio, cache_dir=tmp_path)
    assert other.cache_path != first.cache_path and not other.loaded_from_cache


@pytest.mark.parametrize('damage', ['garbage', 'truncated', 'stale', 'nan'])
def test_corrupt_or_stale_cache_is_rebuilt_with_warning(tmp_path, damage):
    good = _coarse(tmp_path)
    path = good.cache_path
    blob = path.read_bytes()
    if damage == 'garbage':
        path.write_bytes(b'this is not an npz file' * 10)
    elif damage == 'truncated':
        path.write_bytes(blob[: len(blob) // 2])
    else:
        with np.load(path) as npz:
            data = {k: npz[k] for k in npz.files}
        if damage == 'stale':
            data['key'] = np.array('0' * 64)
        else:
            data['omega'] = data['omega'] * np.nan
        with path.open('wb') as fh:
            np.savez(fh, **data)
    with pytest.warns(RuntimeWarning, match='rebuilding'):
        rebuilt = _coarse(tmp_path)
    assert not rebuilt.loaded_from_cache
    assert rebuilt.static_tip_compliance_m_per_n == pytest.approx(
        good.static_tip_compliance_m_per_n, rel=1e-12)
    again = _coarse(tmp_path)  # the rebuilt file is valid again
    assert again.loaded_from_cache


def test_cache_key_depends_on_inputs():
    base = reduced.cache_key(GEOM, MAT, 'default', 6)
    assert base == reduced.cache_key(GEOM, MAT, 'default', 6)
    assert base != reduced.cache_key(replace(GEOM, length_m=36e-3), MAT,
                                     'default', 6)
    assert base != reduced.cache_key(GEOM, replace(MAT, density_kg_m3=1900.0),
                                     'default', 6)
    assert base != reduced.cache_key(GEOM, MAT, 'coarse', 6)
    assert base != reduced.cache_key(GEOM, MAT, 'default', 5)


def test_the_strip_material_takes_youngs_modulus_from_the_actuator():
    # one home for Ye: the actuator constants (Table 1), or the caller's value
    from ipmc_motor_ros.model.actuator import load_actuator_params

    ye = load_actuator_params().constants.youngs_modulus_pa
    assert reduced.load_mechanics().material.youngs_modulus_pa == ye
    assert reduced.load_mechanics(youngs_modulus_pa=1e9).material.youngs_modulus_pa == 1e9


def test_mechanics_yaml_validation(tmp_path):
    text = (config_dir() / 'models' / 'mechanics.yaml').read_text()
    bad = tmp_path / 'mechanics.yaml'
    bad.write_text(text.replace('poisson_ratio: 0.3', 'poisson_ratio: 0.5'))
    with pytest.raises(ConfigError, match='poisson_ratio'):
        reduced.load_mechanics(bad)
    # the modulus has one home, the actuator's constants: the mechanics file may not hold it
    bad.write_text(text.replace('  poisson_ratio: 0.3',
                                '  youngs_modulus_pa: 6.2e+8\n  poisson_ratio: 0.3'))
    with pytest.raises(ConfigError, match='youngs_modulus_pa'):
        reduced.load_mechanics(bad)
    bad.write_text(text.replace('n_modes: 6', 'n_modes: 6\n  mode_count: 6'))
    with pytest.raises(ConfigError, match='mode_count'):
        reduced.load_mechanics(bad)
    bad.write_text(text.replace('resolution: default', 'resolution: ultra'))
    with pytest.raises(ConfigError, match='ultra'):
        reduced.load_mechanics(bad)


def test_from_params(tmp_path):
    params = reduced.load_mechanics()
    model = reduced.StripModel.from_params(GEOM, params, resolution='coarse', n_modes=2,
                                           cache_dir=tmp_path)
    assert model.n_modes == 2 and model.damping_ratio == params.damping_ratio
