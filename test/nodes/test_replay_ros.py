"""Replay over real DDS: same sequence, original spacing, /clock; bags written by rosbags too."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ros_fixtures import (
    CLOCK,
    FA,
    JS,
    REPO,
    T0,
    TYPESTORE,
    cdr,
    clock,
    joint_state,
    multi_array,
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
        self.js_sent = []            # DDS source timestamps (s): when the replay published
        qos = QoSProfile(depth=100)

        def on_js(m, info):
            self.js.append((time.monotonic(), m.position[0]))
            self.js_sent.append(info['source_timestamp'] * 1e-9)
        self.node.create_subscription(JointState, '/joint_states', on_js, qos)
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
    assert f'published {2 * N} messages' in err     # (replay_node's own line)
    # the same sequence, on the remapped name too
    assert [v for _, v in listener.js] == [float(i) for i in range(N)]
    assert listener.fa == [float(i) for i in range(N)]
    # the original spacing: as the replay published it (DDS source timestamps: its own
    # pacing, typically within 1 ms), and as received here (delivery and this process's
    # own scheduling added)
    want = np.diff(recorded_times()) / 1e9
    assert_spacing(np.diff(listener.js_sent), want)
    assert_spacing(np.diff([t for t, _ in listener.js]), want, on_time_s=0.008)
    # /clock generated from the bag's time, increasing, inside the bag's span
    clock = listener.clock
    assert len(clock) >= 20
    assert clock == sorted(clock)
    assert T0 <= clock[0] and clock[-1] <= recorded_times()[-1] + 200_000_000


def test_replay_own_bag(tmp_path, rclpy_context, ros_env):
    write_ours(tmp_path / 'ours')
    replay_and_check(tmp_path / 'ours', rclpy_context, ros_env)


def test_replay_bag_written_by_rosbags(tmp_path, rclpy_context, ros_env):
    write_rosbags(tmp_path / 'theirs')
    replay_and_check(tmp_path / 'theirs', rclpy_context, ros_env)


# -- the replay options: --rate, --loop, --start, --topics; QoS; a recorded /clock ------

class Probe:
    """The test's subscriptions to the replayed topics, and what the graph says about them.

    ``got[topic]`` holds ``(send time, value)``, the send time being the DDS source
    timestamp in s (when the replay published: its own pacing, free of this process's
    scheduling); ``publishers[topic]`` the most replay_node publishers seen on the topic at
    once, ``offered[topic]`` their QoS profile.
    """

    def __init__(self, context):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.node = rclpy.create_node('replay_probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.got = {}
        self.publishers = {}
        self.offered = {}
        self._graph = ()
        self._sampled = 0.0

    def subscribe(self, topic, cls, value, qos=None):
        from rclpy.qos import QoSProfile

        got = self.got.setdefault(topic, [])
        self.node.create_subscription(
            cls, topic, lambda m, info: got.append((info['source_timestamp'] * 1e-9, value(m))),
            qos or QoSProfile(depth=100))

    def values(self, topic):
        return [v for _, v in self.got.get(topic, [])]

    def times(self, topic):
        return np.array([t for t, _ in self.got.get(topic, [])])

    def watch_graph(self, *topics):
        self._graph = topics

    def _sample_graph(self):
        for topic in self._graph:
            infos = [i for i in self.node.get_publishers_info_by_topic(topic)
                     if i.node_name == 'replay_node']
            self.publishers[topic] = max(self.publishers.get(topic, 0), len(infos))
            if infos:
                self.offered[topic] = infos[0].qos_profile

    def spin(self, seconds=0.002):
        self.executor.spin_once(timeout_sec=seconds)
        now = time.monotonic()
        if self._graph and now - self._sampled > 0.05:
            self._sampled = now
            self._sample_graph()

    def spin_until(self, predicate, timeout):
        deadline = time.monotonic() + timeout
        while not predicate() and time.monotonic() < deadline:
            self.spin()
        return predicate()

    def drain(self, seconds=0.3):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.spin(0.01)

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()


def subscribe_ours(probe):
    """Subscribe to what ``write_ours`` recorded (position / first value) and to /clock."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    probe.subscribe('/joint_states', JointState, lambda m: m.position[0])
    probe.subscribe('/actuator_currents', Float64MultiArray, lambda m: m.data[0])
    probe.subscribe('/clock', Clock, lambda m: m.clock.sec * 10**9 + m.clock.nanosec)


#: ``ipmc-motor replay`` options as replay_node parameters: the tests below run the node
#: itself (what the CLI runs; replay_and_check goes through the CLI, its flags included).
OPTION_PARAMS = {'--rate': 'rate', '--start': 'start_offset', '--topics': 'topics',
                 '--wait-for-matched': 'wait_for_matched'}


def replay_params(bag, options):
    """Return replay_node's parameters of ``ipmc-motor replay BAG OPTIONS``."""
    params, key = {'bag': str(bag)}, None
    for word in options:
        if word == '--loop':
            params['loop'], key = True, None
        elif word == '--no-clock':
            params['publish_clock'], key = False, None
        elif word in OPTION_PARAMS:
            key = OPTION_PARAMS[word]
        elif key == 'topics':
            params.setdefault('topics', []).append(word)
        else:
            params[key], key = float(word), None
    return params


def start_replay(bag, env, *options):
    import yaml
    path = Path(bag).parent / 'replay_params.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': replay_params(bag, options)}}))
    cmd = [sys.executable, '-m', 'ipmc_motor_ros.nodes.replay_node', '--ros-args',
           '--params-file', str(path)]
    return subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def replay_to_end(probe, bag, env, *options, timeout=60.0):
    """Run replay_node (``options``: as the CLI's) to its end while spinning; its output."""
    proc = start_replay(bag, env, *options)
    try:
        finished = probe.spin_until(lambda: proc.poll() is not None, timeout)
        if not finished:
            proc.kill()
        out, err = proc.communicate(timeout=20)
        probe.drain()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert finished, f'replay did not finish within {timeout} s: {err}'
    assert proc.returncode == 0, err
    return out + err                 # (replay_node says what it published on stderr)


def assert_spacing(got_s, want_s, on_time_s=0.003):
    """Assert the gaps ``got_s`` keep the recorded ``want_s``: robust to load, not fooled by it.

    The replay keeps an absolute schedule: a message it could not send on time (a shared
    machine starves a process for up to a few tenths of a second) goes out at once, and the
    ones after it are on time again. So each message's lateness is measured against the
    recorded schedule, anchored at the earliest one (lateness 0), and a message is on time
    within ``on_time_s`` (under 1 ms on a quiet machine). Asserted: at least a quarter of the
    gaps, and at least 6, join two on-time messages, among them long and short recorded
    gaps. A replay at a constant rate (lateness 0, 5.8, 11.7 ms, 0, ... for this bag at rate
    2), at the wrong rate (lateness growing or shrinking) or in bursts has no such run of
    on-time pairs, however loaded the machine; a stall over most of the bag fails it too.
    """
    got_s, want_s = np.asarray(got_s), np.asarray(want_s)
    assert len(got_s) == len(want_s) and len(got_s) > 5
    late = np.concatenate([[0.0], np.cumsum(got_s - want_s)])
    on_time = late - late.min() < on_time_s
    kept = on_time[:-1] & on_time[1:]           # the gaps between two on-time messages
    long_ = want_s > want_s.mean()
    assert kept.sum() >= max(6, len(got_s) // 4), \
        (f'{kept.sum()} of {len(got_s)} gaps on time', np.round(late - late.min(), 4))
    assert np.any(kept & long_) and np.any(kept & ~long_), np.round(late - late.min(), 4)


def test_replay_rate_divides_the_spacing(tmp_path, rclpy_context, ros_env):
    write_ours(tmp_path / 'bag')
    probe = Probe(rclpy_context)
    try:
        subscribe_ours(probe)
        out = replay_to_end(probe, tmp_path / 'bag', ros_env, '--rate', '2.0',
                            '--wait-for-matched', '20')
    finally:
        probe.close()
    assert f'published {2 * N} messages' in out
    assert probe.values('/joint_states') == [float(i) for i in range(N)]
    # every gap halved (20/55 ms recorded: 10/27.5 ms replayed; at rate 1 this fails)
    assert_spacing(np.diff(probe.times('/joint_states')), np.diff(recorded_times()) / 2e9)
    # the generated /clock runs at bag time: twice as fast as the wall clock
    t, clock = probe.times('/clock'), np.array(probe.values('/clock'), dtype=float)
    assert len(clock) >= 20 and np.all(np.diff(clock) >= 0)
    slope = np.polyfit(t - t[0], (clock - clock[0]) / 1e9, 1)[0]
    assert 1.6 < slope < 2.4, slope


def test_replay_loop_repeats_until_stopped(tmp_path, rclpy_context, ros_env):
    write_ours(tmp_path / 'bag')
    probe = Probe(rclpy_context)
    proc = start_replay(tmp_path / 'bag', ros_env, '--loop', '--rate', '2',
                        '--wait-for-matched', '20')
    try:
        subscribe_ours(probe)
        # more than twice the bag: the whole bag once, then again, then part of a third pass
        looped = probe.spin_until(lambda: len(probe.got['/joint_states']) >= 2 * N + 5
                                  or proc.poll() is not None, 60.0)
        still_running = proc.poll() is None
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
        probe.drain()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        probe.close()
    assert looped and still_running, f'no second pass within 60 s: {err}'
    assert proc.returncode == 0, err
    got = probe.values('/joint_states')
    # the bag's sequence over and over, from its start each time
    assert got == ([float(i) for i in range(N)] * (len(got) // N + 1))[:len(got)]
    assert len(got) >= 2 * N + 5
    # SIGINT stops between two messages, so the printed count is exact
    published = int(err.split('published ')[1].split()[0])
    assert published == len(got) + len(probe.got['/actuator_currents'])
    # each pass keeps the recorded spacing (divided by the rate)
    t = probe.times('/joint_states')
    for k in range(2):
        assert_spacing(np.diff(t[k * N:(k + 1) * N]), np.diff(recorded_times()) / 2e9)


def test_replay_start_skips_the_beginning(tmp_path, rclpy_context, ros_env):
    write_ours(tmp_path / 'bag')
    start_s = 0.5          # not on a message time: the first kept one is 30 ms later
    start_ns = T0 + int(start_s * 1e9)
    kept = [i for i, t in enumerate(recorded_times()) if t >= start_ns]
    assert 5 < len(kept) < N - 5
    probe = Probe(rclpy_context)
    try:
        subscribe_ours(probe)
        out = replay_to_end(probe, tmp_path / 'bag', ros_env, '--start', str(start_s),
                            '--wait-for-matched', '20')
    finally:
        probe.close()
    assert f'published {2 * len(kept)} messages' in out
    assert probe.values('/joint_states') == [float(i) for i in kept]
    assert probe.values('/actuator_currents') == [float(i) for i in kept]
    assert_spacing(np.diff(probe.times('/joint_states')),
                   np.diff([recorded_times()[i] for i in kept]) / 1e9)
    # the generated /clock starts at the start offset, not at the bag's beginning
    clock = probe.values('/clock')
    assert len(clock) >= 10 and clock == sorted(clock)
    assert start_ns <= clock[0] < start_ns + 500_000_000, clock[0] - start_ns


def replay_joint_states_only(writer, other, tmp_path, context, env):
    """Write a bag with ``writer``, replay it with ``--topics /joint_states``; the probe.

    The probe also watches ``other`` in the graph; the replay's count and the joint
    states are checked here.
    """
    writer(tmp_path / 'bag')
    probe = Probe(context)
    try:
        subscribe_ours(probe)
        probe.watch_graph('/joint_states', other)
        out = replay_to_end(probe, tmp_path / 'bag', env, '--topics', '/joint_states',
                            '--wait-for-matched', '20')
    finally:
        probe.close()
    assert f'published {N} messages' in out
    assert probe.values('/joint_states') == [float(i) for i in range(N)]
    return probe


def test_replay_topics_selects_what_is_published(tmp_path, rclpy_context,
                                                 ros_env):
    probe = replay_joint_states_only(write_ours, '/actuator_currents', tmp_path,
                                     rclpy_context, ros_env)
    assert probe.values('/actuator_currents') == []
    # the deselected topic never had a publisher (the selected one was seen)
    assert probe.publishers['/joint_states'] == 1
    assert probe.publishers['/actuator_currents'] == 0


def write_qos_bag(path):
    """Three topics offered with different QoS; the two latched ones only in the first 0.8 s.

    ``/joint_states`` (best effort, volatile) goes on every 20 ms for 5 s: its position is
    the log time in s from the start, so that the test sees how far the replay is.
    """
    with BagWriter(path) as w:
        js = w.add_topic('/joint_states', JS, qos_profiles=[
            qos_profile(depth=50, reliability='best_effort', durability='volatile')])
        cur = w.add_topic('/actuator_currents', FA, qos_profiles=[
            qos_profile(depth=25, reliability='reliable', durability='transient_local',
                        liveliness='manual_by_topic', deadline_ns=2_000_000_000)])
        volt = w.add_topic('/actuator_voltages', FA, qos_profiles=[
            qos_profile(depth=3, reliability='reliable', durability='transient_local')])
        for i in range(251):
            t = T0 + i * 20_000_000
            w.write(js, cdr(joint_state(t, ['rotor_joint'], [i * 0.02], [0], [0]), JS), t, t)
            if i < 40:
                w.write(cur, cdr(multi_array([i]), FA), t + 1000, t + 1000)
                w.write(volt, cdr(multi_array([i]), FA), t + 2000, t + 2000)


def test_replay_offers_the_recorded_qos(tmp_path, rclpy_context, ros_env):
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        LivelinessPolicy,
        QoSProfile,
        ReliabilityPolicy,
    )
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    write_qos_bag(tmp_path / 'bag')
    probe = Probe(rclpy_context)
    proc = start_replay(tmp_path / 'bag', ros_env)
    try:
        probe.subscribe('/joint_states', JointState, lambda m: m.position[0],
                        QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT))
        probe.watch_graph('/joint_states', '/actuator_currents', '/actuator_voltages')
        # once the replay is 1.5 s in (the latched topics ended at 0.8 s), join late
        assert probe.spin_until(lambda: any(v >= 1.5 for v in probe.values('/joint_states'))
                                or proc.poll() is not None, 60.0)
        assert proc.poll() is None, 'the replay ended before the test joined'
        latched = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for topic in ('/actuator_currents', '/actuator_voltages'):
            probe.subscribe(topic, Float64MultiArray, lambda m: m.data[0], latched)
        # what the replay's writers kept for a late joiner: the recorded depth (min 10)
        probe.spin_until(lambda: len(probe.got['/actuator_currents']) >= 25 and
                         len(probe.got['/actuator_voltages']) >= 10, 20.0)
        probe.drain(0.5)
        assert probe.spin_until(lambda: proc.poll() is not None, 60.0)
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        probe.close()
    assert proc.returncode == 0, err
    offered = probe.offered
    assert set(offered) == {'/joint_states', '/actuator_currents', '/actuator_voltages'}
    assert all(n == 1 for n in probe.publishers.values()), probe.publishers
    assert offered['/joint_states'].reliability == ReliabilityPolicy.BEST_EFFORT
    assert offered['/joint_states'].durability == DurabilityPolicy.VOLATILE
    assert offered['/actuator_currents'].reliability == ReliabilityPolicy.RELIABLE
    assert offered['/actuator_currents'].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert offered['/actuator_currents'].liveliness == LivelinessPolicy.MANUAL_BY_TOPIC
    assert offered['/actuator_currents'].deadline == Duration(seconds=2)
    assert offered['/actuator_voltages'].reliability == ReliabilityPolicy.RELIABLE
    assert offered['/actuator_voltages'].durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert offered['/actuator_voltages'].liveliness == LivelinessPolicy.AUTOMATIC
    # (the graph does not carry the history depth; a late joiner sees it: depth 25 kept
    # the last 25 messages, a recorded depth 3 became the minimum 10)
    assert probe.values('/actuator_currents') == [float(i) for i in range(15, 40)]
    assert probe.values('/actuator_voltages') == [float(i) for i in range(30, 40)]


def write_with_clock(path):
    """``write_ours``' joint states plus a recorded /clock: sim time, 10 ms per message."""
    with BagWriter(path) as w:
        js = w.add_topic('/joint_states', JS, qos_profiles=[qos_profile(depth=10)])
        ck = w.add_topic('/clock', CLOCK, qos_profiles=[qos_profile(depth=10)])
        for i, t in enumerate(recorded_times()):
            w.write(ck, cdr(clock(i * 10_000_000), CLOCK), t, t)
            w.write(js, cdr(joint_state(t, ['rotor_joint'], [float(i)], [0], [0]), JS),
                    t + 1000, t + 1000)


@pytest.mark.parametrize('options', [(), ('--no-clock',)], ids=['default', 'no-clock'])
def test_replay_bag_with_clock_replays_it_as_recorded(tmp_path, rclpy_context,
                                                      ros_env, options):
    write_with_clock(tmp_path / 'bag')
    probe = Probe(rclpy_context)
    try:
        subscribe_ours(probe)
        probe.watch_graph('/clock')
        out = replay_to_end(probe, tmp_path / 'bag', ros_env, '--wait-for-matched', '20',
                            *options)
    finally:
        probe.close()
    assert f'published {2 * N} messages' in out
    # the recorded /clock as it is (sim time from 0), not one generated from the log time;
    # --no-clock only concerns the generated clock
    assert probe.values('/clock') == [i * 10_000_000 for i in range(N)]
    assert probe.publishers['/clock'] == 1
    assert probe.values('/joint_states') == [float(i) for i in range(N)]
    assert_spacing(np.diff(probe.times('/clock')), np.diff(recorded_times()) / 1e9)


def test_replay_topics_without_the_recorded_clock_publish_no_clock(
        tmp_path, rclpy_context, ros_env):
    probe = replay_joint_states_only(write_with_clock, '/clock', tmp_path, rclpy_context,
                                     ros_env)
    # the bag has a /clock (sim time): none generated from the log time in its place
    assert probe.values('/clock') == []
    assert probe.publishers == {'/joint_states': 1, '/clock': 0}
