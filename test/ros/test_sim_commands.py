"""sim_node's command path without a graph: refuse, clip, delay, and the watchdog's 0 V."""

from types import SimpleNamespace

import numpy as np
from std_msgs.msg import Float64MultiArray

from ipmc_motor_ros.model.faults import CommandDelay
from ipmc_motor_ros.ros.sim_commands import Commands
from ipmc_motor_ros.ros.sim_diagnostics import Counters

S = SimpleNamespace(reject_voltage_v=10.0, max_voltage_v=2.5)


def commands(delay_s=0.0):
    return Commands(4, SimpleNamespace(delay=CommandDelay(delay_s, np.zeros(4))), Counters())


def msg(*v):
    return Float64MultiArray(data=[float(x) for x in v])


def test_a_bad_command_is_refused_and_the_last_good_one_stays():
    c = commands()
    assert c.receive(msg(1, 1, 1, 1), S, 0.0, 0.0) == ''
    assert 'refused' in c.receive(msg(1, 1, 1), S, 0.1, 0.1)              # 3 of 4 values
    assert 'refused' in c.receive(msg(1, 1, 1, 11), S, 0.2, 0.2)          # past reject_voltage
    volts, line = c.applied(0.3, 0.3, 0.0)
    assert list(volts) == [1.0] * 4 and line == '' and c.commanded(volts)
    assert c.count.commands == 1 and sum(c.count.rejected.values()) == 2


def test_a_command_past_max_voltage_is_clipped_and_said():
    c = commands()
    c.receive(msg(3, -4, 1, 0), S, 0.0, 0.0)
    volts, _ = c.applied(0.0, 0.0, 0.0)
    assert list(volts) == [2.5, -2.5, 1.0, 0.0] and c.count.saturated_now


def test_the_watchdog_applies_0_v_once_wall_and_simulated_time_both_passed():
    c = commands()
    c.watchdog.set_timeout(0.5)
    c.receive(msg(1, 1, 1, 1), S, 10.0, 2.0)
    assert c.applied(10.4, 2.4, 0.5)[1] == ''                       # neither passed
    volts, line = c.applied(11.0, 2.4, 0.5)                          # only the wall clock
    assert line == '' and c.commanded(volts)
    volts, line = c.applied(11.0, 2.6, 0.5)                          # both: 0 V, said once
    assert list(volts) == [0.0] * 4 and not c.commanded(volts) and 'applying 0 V' in line
    assert c.applied(11.1, 2.7, 0.5)[1] == ''


def test_a_delayed_command_applies_after_the_delay_in_simulated_time():
    c = commands(delay_s=0.3)
    c.receive(msg(1, 1, 1, 1), S, 0.0, 1.0)
    assert list(c.applied(0.0, 1.29, 0.0)[0]) == [0.0] * 4
    assert list(c.applied(0.0, 1.30, 0.0)[0]) == [1.0] * 4
