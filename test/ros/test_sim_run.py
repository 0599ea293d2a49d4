"""sim_node's run and its parameter judge, on a real simulator and without a graph."""

from types import SimpleNamespace

import numpy as np
import pytest
from motor_yaml import motor_yaml

from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.model.scales import StateLimits, load_torque_limit_nm
from ipmc_motor_ros.ros import fault_params as fp
from ipmc_motor_ros.ros.sim_diagnostics import ORDER, sim_values
from ipmc_motor_ros.ros.sim_inputs import SimInputs
from ipmc_motor_ros.ros.sim_model import judge_change
from ipmc_motor_ros.ros.sim_run import SimRun
from ipmc_motor_ros.settings import SimSettings

NAMES = ['ipmc_1', 'ipmc_2', 'ipmc_3', 'ipmc_4']
TICK_S, SUBSTEPS = 0.01, 10


def settings(sim, **changes):
    return SimSettings.from_params({**SimSettings.shipped_defaults(),
                                    **SimSettings.model_defaults(sim.config), **changes})


def new_run(name='paper_stepping'):
    sim = MotorSimulator(load_motor_config(name))
    run = SimRun(sim, now_s=0.0)
    run.apply(settings(sim))
    return run


def volts(v):
    return np.full(4, v)


def test_ticks_advance_the_simulated_time_and_are_counted():
    run = new_run()
    for _ in range(7):
        assert run.step(TICK_S / SUBSTEPS, SUBSTEPS, volts(1.0), TICK_S) == ''
    # the test's own clock: 7 ticks of 10 ms
    assert run.sim_time_s == pytest.approx(0.07, abs=1e-12)
    assert (run.ticks.count, run.steps.count) == (7, 70)
    assert run.sim_total_s == pytest.approx(0.07)
    assert np.all(np.isfinite(run.state.current_a)) and run.stopped == ''


def test_a_reset_and_a_reload_never_turn_the_clock_back():
    run = new_run()
    for _ in range(5):
        run.step(TICK_S / SUBSTEPS, SUBSTEPS, volts(1.0), TICK_S)
    line = run.reset(settings(run.sim))
    assert run.sim_time_s == pytest.approx(0.05) and '0.050 s' in line
    assert run.state.rotor_angle_rad == 0.0 and run.sim.time_s == 0.0
    run.step(TICK_S / SUBSTEPS, SUBSTEPS, volts(1.0), TICK_S)
    assert run.sim_time_s == pytest.approx(0.06)
    run.install(MotorSimulator(load_motor_config('paper_literal')))   # a model reloaded
    assert run.sim_time_s == pytest.approx(0.06) and run.sim.config.name == 'paper_literal'
    run.apply(settings(run.sim))
    run.step(TICK_S / SUBSTEPS, SUBSTEPS, volts(1.0), TICK_S)
    assert run.sim_time_s == pytest.approx(0.07)


def test_an_implausible_state_stops_the_run_until_a_reset():
    run = new_run()
    run.limits = StateLimits(max_speed_radps=1e-12, max_tip_deflection_m=1.0)
    line = ''
    for _ in range(50):                    # 1 V turns the rotor within half a second
        line = run.step(TICK_S / SUBSTEPS, SUBSTEPS, volts(1.0), TICK_S)
        if line:
            break
    assert line.startswith('physics stopped at t = ') and 'rotor speed' in line
    assert run.stopped.startswith('rotor speed') and run.count.simulation_errors == 1
    ticks = run.ticks.count
    run.reset(settings(run.sim))                      # (new limits from the settings)
    assert run.stopped == '' and run.ticks.count == ticks


def test_the_diagnostics_hold_every_value_in_the_documented_order():
    run = new_run()
    run.step(TICK_S / SUBSTEPS, SUBSTEPS, volts(1.0), TICK_S)
    s = settings(run.sim)
    inputs = SimInputs(4)
    inputs.apply(s, run.sim, fp.actuator_fault_defaults(NAMES), NAMES)
    run.count.reject('size', 'a command of 3 values')
    pacer = SimpleNamespace(late_ticks=0, overruns=0)
    watchdog = SimpleNamespace(age_s=lambda now: 0.1, state='ok', trips=0, trip_age_s=0.0)
    values = sim_values(run, s, 1.0, volts(1.0), commanded=True, pacer=pacer,
                        paused=False, watchdog=watchdog, rivals=[], inputs=inputs)
    assert list(values) == [*ORDER, 'rejected_size']
    assert values['sim_time_s'] == pytest.approx(0.01)
    assert values['applied_voltages_v'] == '1 1 1 1'
    assert values['commands_rejected'] == 1 and values['last_rejection'] == 'a command of 3 values'


@pytest.fixture(scope='module')
def judged():
    sim = MotorSimulator(load_motor_config('paper_stepping'))
    s = settings(sim)
    specs = {p.name: p for p in fp.actuator_fault_specs(NAMES)}
    faults = fp.actuator_fault_defaults(NAMES)
    return lambda **ch: judge_change(s, faults, specs, [
        SimpleNamespace(name=k.replace('__', '.'), value=v) for k, v in ch.items()], sim), sim


def test_a_change_is_judged_whole(judged):
    judge, sim = judged
    ok = judge(max_voltage=2.0)
    assert ok.reason == '' and ok.settings.max_voltage_v == 2.0 and ok.sim is None
    assert judge(max_voltage=99.0).settings is None                       # the field range
    # the model's own bound: +- its blocking torque
    limit = load_torque_limit_nm(sim.config)
    assert judge(load_torque=0.5 * limit).reason == ''
    too_much = judge(load_torque=1.5 * limit)
    assert too_much.settings is None and 'load_torque' in too_much.reason
    fault = judge(fault__ipmc_2__open_circuit=True)
    assert fault.reason == '' and fault.faults['fault.ipmc_2.open_circuit'] is True


def test_a_new_model_config_is_loaded_or_refused_with_the_reason(judged, tmp_path):
    judge, _ = judged
    reload = judge(model_config='paper_literal')
    assert reload.reason == '' and reload.sim.config.name == 'paper_literal'
    missing = judge(model_config='no_such_motor')
    assert missing.settings is None and "model_config 'no_such_motor'" in missing.reason
    # a file that loads, with strips that start inside the rotor: refused at the build
    path = motor_yaml(tmp_path / 'tilted.yaml',
                      lambda d: d['stator'].__setitem__('tilt_deg', 3.0))
    tilted = judge(model_config=str(path))
    assert tilted.settings is None and tilted.sim is None
    assert tilted.reason.startswith(f"model_config '{path}': ") and 'into the rotor' in \
        tilted.reason
