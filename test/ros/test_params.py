"""The nodes' parameter declaration pieces (ros/params), without DDS."""

import math

import pytest
import yaml

from ipmc_motor_ros.model.errors import ConfigError, SimulationError
from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.nodes import driver_node, sim_node
from ipmc_motor_ros.settings import DriverSettings, SettingsError, SimSettings
from ipmc_motor_ros.settings import files as ros_params


@pytest.mark.parametrize('cls', [SimSettings, DriverSettings])
def test_every_default_has_one_home_and_passes_its_checks(cls):
    # the shipped YAML holds the node's own defaults, the default motor model the motor's
    # (drive, voltage limit); together every parameter, each valid, the set consistent
    shipped = cls.shipped_defaults()
    from_model = cls.model_defaults(load_motor_config(shipped['model_config']))
    assert not set(shipped) & set(from_model)
    defaults = {**shipped, **from_model}
    assert set(defaults) == {s.name for s in cls.specs()}
    settings = cls.from_params(defaults)            # (refused: SettingsError)
    assert settings.params() == defaults
    for s in cls.specs():
        assert s.check(defaults[s.name]) == '', s.name


@pytest.mark.parametrize('cls', [SimSettings, DriverSettings])
def test_help_names_the_motor_yaml_key_each_model_default_is_read_from(cls):
    # what --help shows as a default's source is a key of the motor YAML (read here as a
    # plain file) that holds the value the node takes (a rate: 1 / the step it names)
    from ipmc_motor_ros.model.config import config_dir
    from ipmc_motor_ros.ros.params import default_text
    name = cls.shipped_defaults()['model_config']
    data = yaml.safe_load((config_dir() / 'models' / f'{name}.yaml').read_text())
    taken = cls.model_defaults(load_motor_config(name))
    for spec in cls.specs():
        if not spec.model_default:
            continue
        source = default_text(spec, {})
        assert source.startswith("model_config's "), source
        key = source.removeprefix("model_config's ")
        inverse = key.startswith('1 / ')
        node = data
        for part in key.removeprefix('1 / ').split('.'):
            node = node[part]
        value = 1.0 / node if inverse else node
        assert value == pytest.approx(taken[spec.name], rel=1e-12), (spec.name, key)


def test_a_model_value_in_the_node_yaml_is_refused(tmp_path):
    bad = tmp_path / 'driver_node.yaml'
    _, params = ros_params.read_parameter_file('driver_node')
    bad.write_text(yaml.safe_dump({'driver_node': {'ros__parameters': {
        **params, 'amplitude': 1.0}}}))
    with pytest.raises(ConfigError, match="'amplitude' takes its default from the motor "
                       r"model \(drive.amplitude_v"):
        ros_params.load_defaults('driver_node', driver_node.SPECS, bad)


def test_descriptor_ranges_and_read_only():
    spec = {s.name: s for s in sim_node.SPECS}
    d = spec['physics_rate'].descriptor()
    # the node's rate range is the model's time-step range: every accepted rate steps
    # (10-99 Hz used to pass the node and fail on every tick)
    lo, hi = d.floating_point_range[0].from_value, d.floating_point_range[0].to_value
    sim = MotorSimulator(load_motor_config('paper_stepping'))
    for rate in (lo, hi):
        sim.step(1.0 / rate, [0.0] * 4)
    for rate in (0.99 * lo, 1.01 * hi):
        with pytest.raises(SimulationError, match='out of range'):
            sim.step(1.0 / rate, [0.0] * 4)
    assert 'out of range' in spec['physics_rate'].check(50.0)
    assert spec['actuator_names'].descriptor().read_only
    assert spec['encoder_counts_per_rev'].descriptor().integer_range[0].from_value == 4
    dspec = {s.name: s for s in driver_node.SPECS}
    assert 'open_loop' in dspec['mode'].descriptor().additional_constraints


def test_spec_checks_name_the_problem():
    spec = {s.name: s for s in sim_node.SPECS}
    assert 'out of range' in spec['publish_rate'].check(0.0)
    assert 'with a dot' in spec['publish_rate'].check(100)
    assert 'not finite' in spec['load_torque'].check(math.nan)
    assert 'unique' in spec['actuator_names'].check(['a', 'a'])
    dspec = {s.name: s for s in driver_node.SPECS}
    assert "'fast' is not one of" in dspec['mode'].check('fast')
    assert 'steps of 2' in dspec['direction'].check(0)
    assert 'outside' in dspec['phase_offsets'].check([0.0, 7.0, 0.0, 0.0])
    shipped = SimSettings.from_params({**SimSettings.shipped_defaults(),
                                       **SimSettings.model_defaults(
                                           load_motor_config('paper_stepping'))})
    with pytest.raises(SettingsError, match='must be an integer multiple of publish_rate'):
        shipped.replace(publish_rate_hz=30.0)
    assert shipped.replace(publish_rate_hz=30.0, physics_rate_hz=900.0).substeps == 30
    with pytest.raises(SettingsError, match=r'reject_voltage \(2.0 V\) must be >= max'):
        shipped.replace(reject_voltage_v=2.0)


def test_load_defaults_errors(tmp_path):
    with pytest.raises(ConfigError, match='not found'):
        ros_params.load_defaults('sim_node', sim_node.SPECS, tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('sim_node:\n  ros__parameters:\n    bogus: 1\n')
    with pytest.raises(ConfigError, match="unknown parameter.*bogus"):
        ros_params.load_defaults('sim_node', sim_node.SPECS, bad)
    bad.write_text('other:\n  x: 1\n')
    with pytest.raises(ConfigError, match='ros__parameters'):
        ros_params.load_defaults('sim_node', sim_node.SPECS, bad)


