"""driver_node's report pieces, on values the test writes: trajectory start, state lines."""

from types import SimpleNamespace

import pytest

from ipmc_motor_ros.model.trajectory import TrajectoryError
from ipmc_motor_ros.ros.drive_report import (
    MAX_START_DELAY_S,
    DriveCounters,
    state_change,
    trajectory_start_delay,
)


def test_a_trajectory_starts_at_its_stamp_as_joint_trajectory_controller_reads_it():
    assert trajectory_start_delay(0.0, 1234.5) == (0.0, '')              # 0: on arrival
    assert trajectory_start_delay(1236.0, 1234.5) == (pytest.approx(1.5), '')
    delay, note = trajectory_start_delay(1230.0, 1234.5)                  # past: now
    assert delay == 0.0 and note == 'trajectory stamped 4.5 s ago: starting now'
    with pytest.raises(TrajectoryError, match='ahead of this node'):
        trajectory_start_delay(1234.5 + MAX_START_DELAY_S + 1.0, 1234.5)


def test_a_state_is_said_once_when_entered():
    settings = SimpleNamespace(encoder_timeout_s=0.5, stall_timeout_s=10.0)
    drive = SimpleNamespace(state='encoder timed out', encoder=(1.25, 0.0),
                            stalled_target_rad=3.0)
    assert state_change('running', drive, settings) == (
        'warn', 'no encoder reading for 0.5 s; applying 0 V')
    assert state_change('encoder timed out', drive, settings) == ('', '')
    drive.state = 'stalled'
    level, line = state_change('running', drive, settings)
    assert level == 'error' and 'in 10 s (at 1.25 rad, target 3 rad)' in line
    drive.state = 'running'
    assert state_change('stalled', drive, settings) == ('', '')


def test_counters():
    c = DriveCounters()
    c.reject('nonfinite', 'a NaN')
    c.reject('nonfinite', 'another NaN')
    c.reject('range', 'too big')
    assert c.rejected == {'nonfinite': 2, 'range': 1} and c.last_rejection == 'too big'
