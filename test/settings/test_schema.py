"""The settings schema: one field is one parameter, checked once, ROS-free.

The references are the test's own: the motor YAML files read as YAML (the ``model=`` paths
are their keys), argparse run on the generated flags, hand-made values out of range.
"""

import argparse
from dataclasses import FrozenInstanceError, dataclass

import pytest

from ipmc_motor_ros.cli.common import setting_flags
from ipmc_motor_ros.model import limits as lim
from ipmc_motor_ros.model.config import config_dir, load_yaml
from ipmc_motor_ros.model.motor import load_motor_config
from ipmc_motor_ros.settings import (
    DriverSettings,
    RecorderSettings,
    ReplaySettings,
    Settings,
    SettingsError,
    SimSettings,
    setting,
)

ALL = [SimSettings, DriverSettings, RecorderSettings, ReplaySettings]


def shipped(cls, model='paper_stepping'):
    return cls.from_params({**cls.shipped_defaults(),
                            **cls.model_defaults(load_motor_config(model))})


@pytest.mark.parametrize('cls', ALL)
def test_every_field_is_one_parameter_with_a_unit_in_its_name(cls):
    fields = cls.fields()
    assert len({f.meta.param for f in fields}) == len(fields)       # one name each
    for f in fields:
        unit = f.meta.unit
        # the Python name says the SI unit the parameter carries (REP 103)
        suffix = {'V': '_v', 's': '_s', 'Hz': '_hz', 'rad': '_rad', 'rad/s': '_radps',
                  'N m': '_nm', 'bytes': '_bytes', 'counts': ('_counts', '_rev'),
                  'V/rad': '_v_per_rad', 'V/(rad s)': '_v_per_rad_s',
                  'V s/rad': '_v_per_radps'}.get(unit)
        if suffix is not None:
            assert f.name.endswith(suffix), (f.name, unit)
        assert f.meta.doc, f.name


@pytest.mark.parametrize('cls', ALL)
def test_the_shipped_settings_round_trip_through_their_parameters(cls):
    s = shipped(cls) if cls in (SimSettings, DriverSettings) else cls.from_params(
        cls.shipped_defaults())
    assert cls.from_params(s.params()) == s
    with pytest.raises(FrozenInstanceError):
        s.__setattr__(cls.fields()[0].name, None)


#: The model= paths that are not the motor YAML's own key: the key, and what of it.
NOT_THE_KEY = {'physics_rate_hz': ('physics.time_step_s', lambda x: 1.0 / x),
               'rotor_dynamics.load_torque_nm': ('rotor.load_torque_nm', lambda x: x)}


@pytest.mark.parametrize('model', ['paper_stepping', 'paper_literal'])
def test_model_defaults_are_the_motor_yamls_values(model):
    # each default read from the YAML file itself, with the test's own walk
    data = load_yaml(config_dir() / 'models' / f'{model}.yaml')

    def key(path):
        node = data
        for part in path.split('.'):
            node = node.get(part) if isinstance(node, dict) else None
        return node
    seen = 0
    for cls in (SimSettings, DriverSettings):
        got = cls.model_defaults(load_motor_config(model))
        for f in cls.fields():
            if not f.meta.model:
                continue
            path, of = NOT_THE_KEY.get(f.meta.model, (f.meta.model, lambda x: x))
            node = key(path)
            assert node is not None, (model, path)
            want = [float(x) for x in node] if isinstance(node, list) else of(float(node))
            assert got[f.meta.param] == pytest.approx(want), (model, f.meta.param)
            seen += 1
    assert seen == 3 + 11                   # the sim's three, the driver's eleven


def test_a_value_is_refused_where_it_is_made_in_rcl_words():
    s = shipped(DriverSettings)
    with pytest.raises(SettingsError, match=r'^max_voltage: 11.0 out of range \[0.0, 10.0\] V'):
        s.replace(max_voltage_v=11.0)
    with pytest.raises(SettingsError, match='write it with a dot'):
        s.with_params({'kp': 1})
    with pytest.raises(SettingsError, match=r"mode: 'fast' is not one of"):
        s.with_params({'mode': 'fast'})
    with pytest.raises(SettingsError, match=r'amplitude \(2.0 V\) must be <= max_voltage'):
        s.replace(amplitude_v=2.0, max_voltage_v=1.5)
    taken = s.with_params({'amplitude': 2.0, 'phase_offsets': [0.0, 1.0, 2.0, 3.0]})
    assert taken.amplitude_v == 2.0 and taken.phase_offsets_rad == (0.0, 1.0, 2.0, 3.0)
    assert s.amplitude_v == 1.0                               # (a new instance)
    # the drive the model runs is the settings' own values
    d = taken.drive
    assert (d.amplitude_v, d.max_voltage_v, d.gains.kp_v_per_rad) == (
        2.0, s.max_voltage_v, s.kp_v_per_rad)
    with pytest.raises(SettingsError, match='no value for'):
        DriverSettings.from_params({'amplitude': 1.0})


def test_the_specs_carry_the_ranges_of_model_limits():
    spec = SimSettings.field_of('max_voltage').spec
    assert (spec.low, spec.high) == lim.VOLTAGE_LIMIT_RANGE_V
    assert spec.model_default == 'drive.max_voltage_v'
    assert DriverSettings.field_of('max_voltage').spec.high == lim.VOLTAGE_LIMIT_RANGE_V[1]
    assert all(s.read_only for s in RecorderSettings.specs() + ReplaySettings.specs())
    assert SimSettings.field_of('fault.command_delay').name == 'fault_command_delay_s'


def test_a_new_parameter_is_one_field():
    @dataclass(frozen=True)
    class Extra(Settings):
        NODE = 'driver_node'
        dead_time_s: float = setting('dead_time', 'switching dead time of the bridge', 's',
                                     0.0, 1e-3)
        phases: int = setting('phases', 'phase count', '', 1, 8, read_only=True)

    assert [s.name for s in Extra.specs()] == ['dead_time', 'phases']
    assert Extra.field_of('dead_time').kind == 'double' and Extra.fields()[1].kind == 'integer'
    assert Extra.specs()[1].read_only
    parser = argparse.ArgumentParser()
    setting_flags(parser, Extra, ['dead_time_s', 'phases'])
    args = parser.parse_args(['--dead-time', '5e-4', '--phases', '4'])
    assert Extra(args.dead_time_s, args.phases).params() == {'dead_time': 5e-4, 'phases': 4}
    with pytest.raises(SystemExit):
        parser.parse_args(['--dead-time', '0.1'])            # out of its range
    with pytest.raises(SettingsError, match='phases: 9 out of range'):
        Extra(0.0, 9)


def test_a_field_of_no_parameter_kind_is_a_type_error():
    @dataclass(frozen=True)
    class Odd(Settings):
        gains: dict = setting('gains', 'a mapping')

    with pytest.raises(TypeError, match='no parameter kind'):
        Odd.fields()


def test_sim_settings_combinations():
    s = shipped(SimSettings)
    assert s.substeps == 10
    with pytest.raises(SettingsError, match='integer multiple'):
        s.replace(publish_rate_hz=300.0)
    with pytest.raises(SettingsError, match=r'reject_voltage \(1.0 V\) must be >= max_voltage'):
        s.replace(reject_voltage_v=1.0)
    f = s.replace(fault_command_delay_s=0.25, fault_encoder_frozen=True).faults(())
    assert f.command_delay_s == 0.25 and f.encoder.frozen and not f.encoder.dropout


def test_every_range_of_a_field_is_a_named_limit():
    # a number written in a settings field (a range, an element range) would be a second
    # source of that limit: every one is a constant of model/limits.py
    import ast
    from pathlib import Path

    def number(n):
        if isinstance(n, ast.UnaryOp):
            return number(n.operand)
        if isinstance(n, ast.BinOp):
            return number(n.left) or number(n.right)
        return isinstance(n, ast.Constant) and type(n.value) in (int, float)

    root = Path(__file__).resolve().parents[2] / 'ipmc_motor_ros' / 'settings'
    written = []
    for path in sorted(root.glob('*.py')):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'setting':
                values = [*node.args[2:], *(k.value for k in node.keywords
                                            if k.arg not in ('step', 'length'))]
                written += [f'{path.name}:{node.lineno}' for v in values if number(v)]
    assert len(list(root.glob('*.py'))) >= 6 and written == []
