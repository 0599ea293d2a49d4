"""Loading and validating the actuator YAML (Tables 1, 2 and the integrator)."""

import copy
import math

import pytest
import yaml

from ipmc_motor_ros.model import actuator as act
from ipmc_motor_ros.model.errors import ConfigError


@pytest.fixture()
def raw():
    with act.default_config_path().open() as fh:
        return yaml.safe_load(fh)


def _write(tmp_path, data):
    path = tmp_path / 'actuator.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def test_defaults_are_the_shipped_file_and_sample1(raw):
    # (the values themselves live in actuator.yaml only; what they give is tested against
    # the paper: Table 3's currents, the steady curvature and deflection, C1(0))
    p = act.load_actuator_params()
    assert p == act.params_from_mapping(raw)
    assert p.sample_id == 1 and act.available_samples() == [1, 2, 3]
    s3 = act.load_actuator_params(sample=3)
    assert s3.constants == p.constants and s3.geometry != p.geometry


DELETE = object()
C = 'constants'


@pytest.mark.parametrize('path, value, words', [
    ((C, 'electrode_resistance_ohm'), DELETE, ['missing', 'electrode_resistance_ohm']),
    ((C, 'youngs_modulus_pa'), '0.62e9', ['youngs_modulus_pa', 'expected a number', "'0.62e9'"]),
    ((C, 'diffusion_resistance_ohm'), math.nan, ['diffusion_resistance_ohm', 'finite']),
    ((C, 'electrode_resistance_ohm'), -1.0,
     ['electrode_resistance_ohm', '-1.0', 'out of range', '(0.0, inf]']),
    ((C, 'dielectric_permittivity_f_per_m'), 0.0, ['dielectric_permittivity', 'out of range']),
    ((C, 'anion_concentration_mol_per_m3'), math.inf, ['anion_concentration', 'finite']),
    ((C, 'resistanse_ohm'), 1.0, ['unknown key', 'resistanse_ohm']),
    (('default_sample',), 9, ['unknown sample 9', '[1, 2, 3]']),
    (('samples', 1, 'length_m'), 0.0, ['samples.1.length_m', 'out of range']),
])
def test_bad_values_raise_config_error_naming_the_problem(tmp_path, raw, path, value, words):
    data = copy.deepcopy(raw)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    with pytest.raises(ConfigError) as info:
        act.load_actuator_params(_write(tmp_path, data))
    for w in words:
        assert w in str(info.value)


def test_unknown_sample_argument_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match='unknown sample 4'):
        act.load_actuator_params(sample=4)
    with pytest.raises(ConfigError, match='not found'):
        act.load_actuator_params(tmp_path / 'nope.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('constants: [1, 2\n')
    with pytest.raises(ConfigError, match='cannot read'):
        act.load_actuator_params(bad)


def test_samples_differ_only_in_geometry():
    p1, p2, p3 = (act.load_actuator_params(sample=s) for s in (1, 2, 3))
    assert p1.constants == p2.constants == p3.constants
    assert p1.with_sample(3, p3.geometry) == p3
