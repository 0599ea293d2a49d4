"""sim_node's fault.* parameters map onto the model's Faults one for one (no DDS)."""

import pytest

from ipmc_motor_ros.model import faults as fl
from ipmc_motor_ros.model.motor import load_motor_config
from ipmc_motor_ros.ros import fault_params as fp
from ipmc_motor_ros.settings import SettingsError, SimSettings

NAMES = ['ipmc_1', 'ipmc_2']
SHIPPED = {**SimSettings.shipped_defaults(),
           **SimSettings.model_defaults(load_motor_config('paper_stepping'))}


def values(**changes):
    v = {**fp.actuator_fault_defaults(NAMES), 'fault.encoder_dropout': False,
         'fault.encoder_frozen': False, 'fault.encoder_noise': 0.0,
         'fault.command_delay': 0.0}
    v.update({k.replace('__', '.'): x for k, x in changes.items()})
    return v


def faults_from_params(v, names):
    """Return the Faults sim_node injects for parameter values ``v`` (as _apply_faults)."""
    return SimSettings.from_params({**SHIPPED, **v}).faults(fp.actuator_faults(v, names))


def test_the_defaults_are_a_healthy_motor():
    f = faults_from_params(values(), NAMES)
    assert f.actuators == (fl.HEALTHY, fl.HEALTHY) and f.describe() == ''
    assert {s.name for s in fp.actuator_fault_specs(NAMES)} == set(fp.actuator_fault_defaults(
        NAMES))


@pytest.mark.parametrize('param, value, field, k', [
    ('fault.ipmc_2.resistance_factor', 7.0, 'resistance_factor', 1),
    ('fault.ipmc_1.open_circuit', True, 'open_circuit', 0),
    ('fault.ipmc_2.short_circuit', True, 'short_circuit', 1),
    ('fault.ipmc_1.dehydration_rate', 0.02, 'dehydration_rate_per_s', 0),
    ('fault.ipmc_2.stuck', True, 'stuck', 1),
])
def test_each_actuator_parameter_is_its_fault(param, value, field, k):
    f = faults_from_params({**values(), param: value}, NAMES)
    assert getattr(f.actuator(k), field) == value
    assert f.actuator(1 - k) == fl.HEALTHY


def test_the_encoder_and_command_parameters():
    f = faults_from_params({**values(), 'fault.encoder_dropout': True,
                            'fault.encoder_frozen': True, 'fault.encoder_noise': 4.0,
                               'fault.command_delay': 0.7}, NAMES)
    assert f.encoder == fl.EncoderFault(dropout=True, frozen=True, extra_noise_counts=4.0)
    assert f.command_delay_s == 0.7


def test_what_cannot_hold_together_is_named():
    reason, which = fp.fault_check({**values(), 'fault.ipmc_1.open_circuit': True,
                                    'fault.ipmc_1.short_circuit': True})
    assert 'open or shorted, not both' in reason and 'fault.ipmc_1.open_circuit' in which
    with pytest.raises(SettingsError, match=r'fault.command_delay: 20.0 out of range'):
        faults_from_params({**values(), 'fault.command_delay': 20.0}, NAMES)
    reason, _ = fp.fault_check({**values(), 'fault.ipmc_2.resistance_factor': -1.0})
    assert 'resistance_factor' in reason
    assert fp.fault_check(values()) == ('', ())
