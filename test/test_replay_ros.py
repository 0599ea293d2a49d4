"""Replay over real DDS: same sequence, original spacing, /clock; bags written by rosbags too."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest
from ros_fixtures import (
    FA,
    JS,
    REPO,
    T0,
    TYPESTORE,
    cdr,
    joint_state,
    multi_array,
    ros_context,  # noqa: F401 (fixture)
    ros_env,  # noqa: F401 (fixture)
)

from ipmc_motor_ros.bag import BagWriter
from ipmc_motor_ros.bag.metadata import qos_profile

pytestmark = [pytest.mark.ros, pytest.mark.slow]
N = 40
# irregular spacing (ms) so that a replay at a constant rate would not pass
GAPS_MS = [20 if i % 3 else 55 for i in range(N)]


def recorded_times():
    times, t = [], T0
    for gap in GAPS_MS:
        times.append(t)
        t += gap * 1_000_000
    return times


def write_ours(path):
    with BagWriter(path) as w:
        a = w.add_topic('/joint_states', JS, qos_profiles=[qos_profile(depth=10)])
        b = w.add_topic('/actuator_currents', FA, qos_profiles=[qos_profile(depth=10)])
        for i, t in enumerate(recorded_times()):
            w.write(a, cdr(joint_state(t, ['rotor_joint'], [float(i)], [0], [0]), JS), t, t)
            w.write(b, cdr(multi_array([i, 0, 0, 0]), FA), t + 1000, t + 1000)


def write_rosbags(path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        a = w.add_connection('/joint_states', JS, typestore=TYPESTORE)
        b = w.add_connection('/actuator_currents', FA, typestore=TYPESTORE)
        for i, t in enumerate(recorded_times()):
            w.write(a, t, cdr(joint_state(t, ['rotor_joint'], [float(i)], [0], [0]), JS))
            w.write(b, t + 1000, cdr(multi_array([i, 0, 0, 0]), FA))


class Listener:
    def __init__(self, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node = rclpy.create_node('replay_listener', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.js, self.fa, self.clock = [], [], []
        qos = QoSProfile(depth=100)
        self.node.create_subscription(
            JointState, '/joint_states',
            lambda m: self.js.append((time.monotonic(), m.position[0])), qos)
        self.node.create_subscription(
            Float64MultiArray, '/renamed_currents', lambda m: self.fa.append(m.data[0]), qos)
        self.node.create_subscription(
            Clock, '/clock',
            lambda m: self.clock.append(m.clock.sec * 10**9 + m.clock.nanosec), qos)

    def spin_while(self, proc, timeout):
        deadline = time.monotonic() + timeout
        while proc.poll() is None and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.002)
        end = time.monotonic() + 0.3  # take what is still queued
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
        return proc.poll() is not None

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()


def replay_and_check(bag, context, env):
    listener = Listener(context)
    cmd = [sys.executable, '-m', 'ipmc_motor_ros.cli', 'replay', str(bag),
           '--remap', 'actuator_currents:=/renamed_currents', '--wait-for-matched', '20']
    proc = subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        finished = listener.spin_while(proc, 60.0)
        if not finished:
            proc.kill()
        out, err = proc.communicate(timeout=20)
    finally:
        listener.close()
    assert finished and proc.returncode == 0, err
    assert f'published {2 * N} messages' in out
    # the same sequence, on the remapped name too
    assert [v for _, v in listener.js] == [float(i) for i in range(N)]
    assert listener.fa == [float(i) for i in range(N)]
    # the original spacing
    got = np.diff([t for t, _ in listener.js])
    want = np.diff(recorded_times()) / 1e9
    err = np.abs(got - want)
    # (typically within 1 ms; the max allows one scheduling hiccup of a loaded machine)
    assert np.median(err) < 0.005 and err.max() < 0.1, (got, want)
    # /clock generated from the bag's time, increasing, inside the bag's span
    clock = listener.clock
    assert len(clock) >= 20
    assert clock == sorted(clock)
    assert T0 <= clock[0] and clock[-1] <= recorded_times()[-1] + 200_000_000


def test_replay_own_bag(tmp_path, ros_context, ros_env):  # noqa: F811
    write_ours(tmp_path / 'ours')
    replay_and_check(tmp_path / 'ours', ros_context, ros_env)


def test_replay_bag_written_by_rosbags(tmp_path, ros_context, ros_env):  # noqa: F811
    write_rosbags(tmp_path / 'theirs')
    replay_and_check(tmp_path / 'theirs', ros_context, ros_env)
