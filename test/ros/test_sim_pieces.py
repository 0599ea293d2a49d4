"""sim_node's ROS-free pieces on a real simulator: its inputs and its own diagnostics."""

import numpy as np
import pytest

from ipmc_motor_ros.model.faults import HEALTHY
from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.ros import fault_params as fp
from ipmc_motor_ros.ros.sim_diagnostics import Counters, simulator_values
from ipmc_motor_ros.ros.sim_inputs import SimInputs
from ipmc_motor_ros.settings import SimSettings

NAMES = ['ipmc_1', 'ipmc_2', 'ipmc_3', 'ipmc_4']


@pytest.fixture(scope='module')
def sim():
    return MotorSimulator(load_motor_config('paper_stepping'))


def shipped(sim):
    return SimSettings.from_params({**SimSettings.shipped_defaults(),
                                    **SimSettings.model_defaults(sim.config)})


def test_inputs_inject_what_the_parameters_say_and_say_it_once(sim):
    s = shipped(sim)
    faults = fp.actuator_fault_defaults(NAMES)
    inputs = SimInputs(4)
    assert inputs.apply(s, sim, faults, NAMES) == ('', '')          # healthy, said once
    first = inputs.encoder
    assert inputs.apply(s, sim, faults, NAMES) == ('', '') and inputs.encoder is first
    shorted = {**faults, 'fault.ipmc_2.short_circuit': True}
    level, line = inputs.apply(s.replace(fault_command_delay_s=0.25), sim, shorted, NAMES)
    assert level == 'warn' and 'ipmc_2' in line and 'short circuit' in line
    assert sim.faults.actuators[1].short_circuit and sim.faults.actuators[0] == HEALTHY
    assert inputs.delay.delay_s == 0.25 and inputs.encoder is first  # (same encoder)
    assert inputs.apply(s, sim, faults, NAMES) == ('info', 'faults cleared: the motor is '
                                                           'healthy')
    assert sim.faults.actuators[1] == HEALTHY and inputs.delay.delay_s == 0.0
    inputs.apply(s.replace(encoder_seed=7), sim, faults, NAMES)
    assert inputs.encoder is not first                              # a new history


def test_the_simulators_own_figures_of_a_motor_at_rest(sim):
    sim.reset()
    v = simulator_values(sim)
    assert v['penetration_m'] == pytest.approx(0.0, abs=1e-9)
    assert v['contacts_in_force'] == 0 and v['contact_solver_failures'] == 0
    assert v['hydration'] == '1 1 1 1'
    assert v['peak_stretch_m'] == pytest.approx(0.0, abs=1e-9)
    sim.advance(sim.config.time_step_s, 200, np.full(4, 1.0))      # 0.2 s at 1 V
    assert 0.0 < simulator_values(sim)['peak_surface_strain'] < v['surface_strain_limit']
    sim.reset()


def test_counters_keep_the_last_twenty_errors():
    c = Counters()
    for k in range(25):
        c.error(f'e{k}')
    c.reject('range', 'too big')
    assert c.errors == [f'e{k}' for k in range(5, 25)]
    assert c.rejected == {'range': 1} and c.last_rejection == 'too big'
