"""driver_node's inputs, output and parameter judge on a real drive, without a graph."""

from types import SimpleNamespace

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ipmc_motor_ros.model import drive as dr
from ipmc_motor_ros.model.motor import load_motor_config
from ipmc_motor_ros.ros.drive_inputs import DriveInputs, judge_change, shape_output
from ipmc_motor_ros.ros.drive_report import DriveCounters
from ipmc_motor_ros.settings.driver import DriverSettings

CFG = load_motor_config('paper_stepping')


def made(**fields):
    s = DriverSettings.for_model(CFG, **fields)
    drive = dr.MotorDrive(CFG, s.drive)
    return s, DriveInputs(drive, DriveCounters(), 'rotor_joint')


def test_commands_in_range_reach_the_drive_and_others_are_refused_and_counted():
    s, inputs = made()
    assert inputs.velocity(Float64(data=0.1), s) == ('', '')
    assert inputs.drive.speed_command == 0.1
    level, line = inputs.velocity(Float64(data=10 * s.max_speed_radps), s)
    assert level == 'refused' and 'velocity_command' in line
    assert inputs.drive.speed_command == 0.1                        # the last good one
    level, _ = inputs.position(Float64(data=float('nan')), s)
    assert level == 'refused' and inputs.count.rejected


def test_a_bridge_repeating_its_joint_command_sends_it_once():
    s, inputs = made(command='position')
    msg = JointState(name=['rotor_joint'], position=[1.0])
    assert inputs.joint_command(msg, s)[0] != 'refused'
    assert inputs.drive.position_command is not None
    inputs.drive.position_command = None                             # (as if it moved on)
    assert inputs.joint_command(msg, s) == ('', '') and inputs.drive.position_command is None
    assert inputs.joint_command(JointState(name=['other'], position=[1.0]), s)[0] == 'refused'


def _trajectory(*points):
    return JointTrajectory(joint_names=['rotor_joint'], points=[
        JointTrajectoryPoint(positions=[p], time_from_start=Duration(sec=int(t)))
        for t, p in points])


def test_a_trajectory_needs_an_active_node_and_an_encoder_reading():
    s, inputs = made(mode='closed_loop', command='position')
    traj = _trajectory((2, 0.5), (4, 1.0))
    said = inputs.trajectory(traj, s, active=False, now_s=0.0, drive_time_s=0.0)
    assert said[-1][0] == 'refused' and 'inactive' in said[-1][1]
    said = inputs.trajectory(traj, s, active=True, now_s=0.0, drive_time_s=0.0)
    assert said[-1][0] == 'refused' and 'no encoder reading' in said[-1][1]
    assert inputs.encoder(JointState(name=['rotor_joint'], position=[0.0], velocity=[0.0]),
                          5.0) == ('', '')
    assert inputs.encoder_wall_s == 5.0
    said = inputs.trajectory(traj, s, active=True, now_s=0.0, drive_time_s=0.0)
    assert said[-1] == ('info', 'following a trajectory of 2 points, 4 s, to 1 rad')
    assert inputs.drive.trajectory is not None


def test_the_output_is_n_finite_values_with_the_deadband_applied():
    s = SimpleNamespace(output_deadband_v=0.1)
    c = DriveCounters()
    u, line = shape_output(np.array([0.05, -0.2, 1.0, -0.09]), 4, s, c, True)
    assert list(u) == [0.0, -0.2, 1.0, 0.0] and line == ''
    assert (c.ticks, c.saturated_ticks, c.saturated) == (1, 1, True)
    u, line = shape_output(np.array([np.nan, 0, 0, 0]), 4, s, c, False)
    assert list(u) == [0.0] * 4 and 'publishing 0 V' in line and c.ticks == 2


@pytest.mark.parametrize('name, value, words', [
    ('model_config', 'no_such_motor', "model_config 'no_such_motor'"),
    ('phase_offsets', [0.0, 1.0], 'phase_offsets: 2 values, expected 4'),
    ('amplitude', 9.0, 'amplitude'),
])
def test_a_change_that_does_not_fit_is_refused_with_the_reason(name, value, words):
    s, _ = made()
    new, cfg, reason = judge_change(s, [SimpleNamespace(name=name, value=value)], 4)
    assert new is None and cfg is None and words in reason


def test_a_new_model_is_loaded_with_the_change():
    s, _ = made()
    new, cfg, reason = judge_change(
        s, [SimpleNamespace(name='model_config', value='paper_literal')], 4)
    assert reason == '' and cfg.name == 'paper_literal' and new.model_config == 'paper_literal'
