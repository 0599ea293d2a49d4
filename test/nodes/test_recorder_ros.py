"""recorder_node over real DDS: round trip read back by mcap_ros2 and rosbags; SIGKILL+recover."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from ros_fixtures import (
    REPO,
    doctor_errors,
    run_cli,
    wait_until,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
TICKS = 150
BURST = 80               # messages per topic published back to back before SIGTERM
SENT = TICKS + BURST


def start_recorder(env, out, *params):
    cmd = [sys.executable, '-m', 'ipmc_motor_ros.nodes.recorder_node', '--ros-args',
           '-p', f'output:={out}', '-p', 'discovery_period:=0.05', *params]
    return subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def stop(proc, sig=signal.SIGINT, timeout=20.0):
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f'recorder did not stop within {timeout} s: {err}')
    return proc.returncode, out, err


def topic_counts(bag):
    """Return {topic: message count} of a recorded bag."""
    from ipmc_motor_ros.bag import BagReader
    with BagReader(bag) as r:
        return {t: i.message_count for t, i in r.topics.items()}


class Publishers:
    """The four message kinds the suite records, published from the test process."""

    def __init__(self, context):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        self.node = rclpy.create_node('bag_test_publisher', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pubs = {
            '/joint_states': self.node.create_publisher(JointState, 'joint_states', reliable),
            '/actuator_currents': self.node.create_publisher(Float64MultiArray,
                                                             'actuator_currents', reliable),
            '/clock': self.node.create_publisher(
                Clock, '/clock', QoSProfile(depth=10,
                                            reliability=ReliabilityPolicy.BEST_EFFORT)),
            '/diagnostics': self.node.create_publisher(DiagnosticArray, '/diagnostics',
                                                       reliable),
        }
        self.types = {'/joint_states': JointState, '/actuator_currents': Float64MultiArray,
                      '/clock': Clock, '/diagnostics': DiagnosticArray}
        self.sent = {t: [] for t in self.pubs}

    def spin(self, seconds):
        self.executor.spin_once(timeout_sec=seconds)

    def matched(self, topics=None):
        return all(self.pubs[t].get_subscription_count() > 0 for t in (topics or self.pubs))

    def publish_tick(self, i):
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        from std_msgs.msg import MultiArrayDimension

        stamp = self.node.get_clock().now().to_msg()
        js = self.types['/joint_states']()
        js.header.stamp = stamp
        js.name = ['rotor_joint']
        js.position, js.velocity, js.effort = [i * 0.01], [0.5], [-1e-4 * i]
        fa = self.types['/actuator_currents']()
        fa.layout.dim = [MultiArrayDimension(label='actuator', size=4, stride=4)]
        fa.data = [1e-3 * i, 2e-3, -3e-3, 4e-3 * i]
        ck = self.types['/clock']()
        ck.clock.sec, ck.clock.nanosec = i // 100, (i % 100) * 10_000_000
        dg = self.types['/diagnostics']()
        dg.header.stamp = stamp
        dg.status = [DiagnosticStatus(level=DiagnosticStatus.OK, name='sim', message=f'tick {i}',
                                      values=[KeyValue(key='i', value=str(i))])]
        for topic, msg, value in (('/joint_states', js, js.position[0]),
                                  ('/actuator_currents', fa, fa.data[3]),
                                  ('/clock', ck, (ck.clock.sec, ck.clock.nanosec)),
                                  ('/diagnostics', dg, f'tick {i}')):
            self.pubs[topic].publish(msg)
            self.sent[topic].append(value)

    def close(self):
        self.executor.remove_node(self.node)
        self.node.destroy_node()


def acked(pub, timeout_s=10.0):
    """Wait until the subscribers of ``pub`` acknowledged all it published; True if so.

    (Before a stop or a destroyed writer: what is still in flight then cannot be promised;
    a best-effort writer returns at once.)
    """
    from rclpy.duration import Duration
    return pub.wait_for_all_acked(Duration(seconds=timeout_s))


def publish_ticks(pubs, n, rate=150.0):
    t0 = time.monotonic()
    for i in range(n):
        pubs.publish_tick(i)
        target = t0 + (i + 1) / rate
        while time.monotonic() < target:
            pubs.spin(max(0.0, min(0.005, target - time.monotonic())))


def record_ticks(env, bag, pubs, topics, *params):
    """Record ``TICKS`` ticks of ``topics`` (once subscribed) and stop; return (code, err)."""
    proc = start_recorder(env, bag, '-p', f'topics:=[{", ".join(topics)}]', *params)
    try:
        assert wait_until(lambda: pubs.matched(['/' + t.lstrip('/') for t in topics]), 30.0,
                          pubs.spin), 'recorder never subscribed'
        publish_ticks(pubs, TICKS)
        for t in topics:                    # stopped once its readers have every message
            assert acked(pubs.pubs['/' + t.lstrip('/')]), t
        code, _, err = stop(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        pubs.close()
    return code, err


def test_record_round_trip(tmp_path, rclpy_context, ros_env):
    bag = tmp_path / 'rec'
    pubs = Publishers(rclpy_context)
    code, err = record_ticks(ros_env, bag, pubs,
                             ['joint_states', 'actuator_currents', '/clock', '/diagnostics'])
    assert code == 0, err
    assert f'{bag}:' in err

    # mcap + mcap_ros2
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    mcap_file = bag / 'rec_0.mcap'
    got = {t: [] for t in pubs.sent}
    times = []
    with mcap_file.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        for ch in summary.channels.values():
            assert 'offered_qos_profiles' in ch.metadata and ch.metadata['topic_type_hash']
        for _, channel, message, m in reader.iter_decoded_messages():
            times.append((message.publish_time, message.log_time))
            if channel.topic == '/joint_states':
                assert list(m.name) == ['rotor_joint'] and m.velocity[0] == 0.5
                got[channel.topic].append(m.position[0])
            elif channel.topic == '/actuator_currents':
                assert m.layout.dim[0].label == 'actuator' and len(m.data) == 4
                got[channel.topic].append(m.data[3])
            elif channel.topic == '/clock':
                got[channel.topic].append((m.clock.sec, m.clock.nanosec))
            else:
                got[channel.topic].append(m.status[0].message)
    assert types == {'/joint_states': 'sensor_msgs/msg/JointState',
                     '/actuator_currents': 'std_msgs/msg/Float64MultiArray',
                     '/clock': 'rosgraph_msgs/msg/Clock',
                     '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray'}
    for topic in ('/joint_states', '/actuator_currents', '/diagnostics'):  # reliable
        assert got[topic] == pubs.sent[topic], topic
    # /clock is best effort: recorded with a best-effort subscription, in order, few losses
    clock = got['/clock']
    assert len(clock) >= 0.9 * TICKS and clock == sorted(clock)
    assert set(clock) <= set(pubs.sent['/clock'])
    # publish time = source time <= log time = receive time, both wall clock (ns)
    assert all(0 <= lt - pt < 5e9 for pt, lt in times)
    assert abs(times[0][1] - time.time_ns()) < 600e9

    # rosbags, through metadata.yaml
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        conns = {c.topic: c for c in r.connections}
        assert {t: c.msgtype for t, c in conns.items()} == types
        assert {t: c.msgcount for t, c in conns.items()} == {t: len(v) for t, v in got.items()}
        assert conns['/clock'].ext.offered_qos_profiles[0].reliability.name == 'BEST_EFFORT'
        assert conns['/joint_states'].ext.offered_qos_profiles[0].reliability.name == \
            'RELIABLE'
        values = [r.deserialize(raw, c.msgtype).data[3]
                  for c, _, raw in r.messages([conns['/actuator_currents']])]
        assert values == pubs.sent['/actuator_currents']
    assert doctor_errors(mcap_file) == []
    info = run_cli('bag', 'info', str(bag), env=ros_env)
    assert info.returncode == 0 and f'{TICKS} msgs' in info.stdout


def test_sigkill_mid_run_then_recover(tmp_path, rclpy_context, ros_env):
    bag = tmp_path / 'killed'
    pubs = Publishers(rclpy_context)
    proc = start_recorder(ros_env, bag, '-p', 'topics:=[joint_states]',
                          '-p', 'chunk_size:=4096', '-p', 'chunk_interval:=0.1')
    mcap_file = bag / 'killed_0.mcap'
    try:
        assert wait_until(lambda: pubs.matched(['/joint_states']), 30.0, pubs.spin), \
            'recorder never subscribed'
        publish_ticks(pubs, 200)
        # wait until at least a few chunks are on disk, then kill -9 mid-recording
        assert wait_until(lambda: mcap_file.exists() and mcap_file.stat().st_size > 8000,
                          10.0, pubs.spin)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        pubs.close()
    assert not (bag / 'metadata.yaml').exists()
    from ros_fixtures import complete_chunk_messages
    expected = complete_chunk_messages(mcap_file)
    assert expected > 0
    result = run_cli('bag', 'recover', str(bag), env=ros_env)
    assert result.returncode == 0, result.stderr
    assert f'{expected} messages' in result.stdout
    from ipmc_motor_ros.bag import BagReader
    with BagReader(bag) as r:
        positions = [m.position[0] for _, m in r.decoded(['/joint_states'])]
    # every message of every complete chunk, in publishing order, none missing in between
    assert positions == pubs.sent['/joint_states'][:expected]
    assert doctor_errors(mcap_file) == []


def test_a_stop_beside_a_running_publisher_keeps_all_it_sent_before(tmp_path,
                                                                    rclpy_context, ros_env):
    # the publisher goes on through the stop, as a sim does: the final drain ends at its
    # first message sent after the stop, and every message sent before is in the bag
    from ipmc_motor_ros.bag import BagReader

    bag = tmp_path / 'through'
    pubs = Publishers(rclpy_context)
    proc = start_recorder(ros_env, bag, '-p', 'topics:=[joint_states]')
    try:
        assert wait_until(lambda: pubs.matched(['/joint_states']), 30.0, pubs.spin)
        publish_ticks(pubs, 100, rate=200.0)
        before = len(pubs.sent['/joint_states'])     # all sent before the signal
        proc.send_signal(signal.SIGINT)
        i, deadline = before, time.monotonic() + 20.0
        while proc.poll() is None and time.monotonic() < deadline:
            pubs.publish_tick(i)                     # (on through the stop, at ~200 Hz)
            pubs.spin(0.005)
            i += 1
        code, _, err = stop(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        pubs.close()
    assert code == 0, err
    with BagReader(bag) as r:
        got = [round(m.position[0] / 0.01) for _, m in r.decoded(['/joint_states'])]
    assert got[:before] == list(range(before)) and got == list(range(len(got))), got[-5:]


def test_late_joining_and_dropped_topics_keep_recording(tmp_path, rclpy_context,
                                                         ros_env):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    bag = tmp_path / 'late'
    pubs = Publishers(rclpy_context)
    proc = start_recorder(ros_env, bag, '-p', 'topics:=[joint_states, actuator_efforts]')
    reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    late = None
    try:
        assert wait_until(lambda: pubs.matched(['/joint_states']), 30.0, pubs.spin)
        publish_ticks(pubs, 50)
        # a topic that appears only now, while joint_states stops (its publisher goes away,
        # once the recorder has its messages: a writer destroyed earlier takes the messages
        # still in flight with it, a loaded host's recorder had only 23 of 50 in CI)
        late = pubs.node.create_publisher(Float64MultiArray, 'actuator_efforts', reliable)
        assert acked(pubs.pubs['/joint_states'])
        pubs.node.destroy_publisher(pubs.pubs.pop('/joint_states'))
        assert wait_until(lambda: late.get_subscription_count() > 0, 30.0, pubs.spin), \
            'recorder never subscribed to the late topic'
        for i in range(40):
            late.publish(Float64MultiArray(data=[float(i)]))
            pubs.spin(0.005)
        assert acked(late)
        assert proc.poll() is None          # still recording
        code, _, err = stop(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        pubs.close()
    assert code == 0, err
    assert topic_counts(bag) == {'/joint_states': 50, '/actuator_efforts': 40}


def test_all_topics_records_every_topic_but_the_hidden_ones(tmp_path, rclpy_context,
                                                            ros_env):
    from std_msgs.msg import Empty
    bag = tmp_path / 'all'
    pubs = Publishers(rclpy_context)
    hidden = pubs.node.create_publisher(Empty, '/_ipmc_started/t1_p1', 10)
    proc = start_recorder(ros_env, bag, '-p', 'all_topics:=true')
    try:
        assert wait_until(lambda: pubs.matched(), 30.0, pubs.spin)
        publish_ticks(pubs, 20)
        hidden.publish(Empty())
    finally:
        try:
            code, _, err = stop(proc)
        finally:
            pubs.close()
    assert code == 0, err
    topics = set(topic_counts(bag))
    assert '/joint_states' in topics and '/actuator_currents' in topics
    assert not any('_ipmc_started' in t for t in topics), topics


def test_sigterm_finishes_the_bag_cleanly(tmp_path, rclpy_context, ros_env):
    import yaml
    from mcap.reader import make_reader
    from mcap.records import Footer
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    bag = tmp_path / 'term'
    reliable = ('/joint_states', '/actuator_currents', '/diagnostics')
    pubs = Publishers(rclpy_context)
    proc = start_recorder(ros_env, bag, '-p',
                          'topics:=[joint_states, actuator_currents, /diagnostics]')
    try:
        assert wait_until(lambda: pubs.matched(reliable), 30.0, pubs.spin), \
            'recorder never subscribed'
        publish_ticks(pubs, TICKS)
        # then a burst (within the publishers' depth of 100) and SIGTERM as soon as the
        # recorder's readers have acknowledged it: every message the recorder received
        # before the signal must be in the bag (what is still in flight on the wire when a
        # process is told to stop cannot be promised; the bounded wait keeps a loaded
        # machine's retransmits out of the verdict)
        for i in range(TICKS, TICKS + BURST):
            pubs.publish_tick(i)
        for topic in reliable:
            assert acked(pubs.pubs[topic]), topic
        code, _, err = stop(proc, signal.SIGTERM)
    finally:
        if proc.poll() is None:
            proc.kill()
        pubs.close()
    assert code == 0, err
    assert f'{bag}: {3 * SENT} messages' in err
    mcap_file = bag / 'term_0.mcap'

    # a finished MCAP file: footer and summary (statistics, channels) read by mcap
    with mcap_file.open('rb') as f:
        records = list(StreamReader(f, validate_crcs=True).records)
        assert isinstance(records[-1], Footer) and records[-1].summary_start > 0
        f.seek(0)
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == 3 * SENT
        topic_of = {c.id: c.topic for c in summary.channels.values()}
        assert sorted(topic_of.values()) == sorted(reliable)
        assert {topic_of[c]: n for c, n in summary.statistics.channel_message_counts.items()} \
            == {t: SENT for t in reliable}
        got = {t: [] for t in reliable}
        for _, channel, _, m in reader.iter_decoded_messages():
            got[channel.topic].append(
                m.position[0] if channel.topic == '/joint_states' else
                m.data[3] if channel.topic == '/actuator_currents' else m.status[0].message)
    for topic in reliable:
        assert got[topic] == pubs.sent[topic], topic

    # metadata.yaml written at the end, with every message counted
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == 3 * SENT
    assert info['relative_file_paths'] == ['term_0.mcap']
    assert {t['topic_metadata']['name']: t['message_count']
            for t in info['topics_with_message_count']} == {t: SENT for t in reliable}

    # rosbags, through metadata.yaml
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        conns = {c.topic: c for c in r.connections}
        assert {t: c.msgcount for t, c in conns.items()} == {t: SENT for t in reliable}
        positions = [r.deserialize(raw, c.msgtype).position[0]
                     for c, _, raw in r.messages([conns['/joint_states']])]
    assert positions == pubs.sent['/joint_states']
    assert doctor_errors(mcap_file) == []


def test_under_use_sim_time_the_log_time_is_the_graphs_time(
        tmp_path, rclpy_context, ros_env):
    from mcap.reader import make_reader
    bag = tmp_path / 'sim'
    pubs = Publishers(rclpy_context)
    # /clock: tick i is i x 10 ms
    code, err = record_ticks(ros_env, bag, pubs, ['joint_states', '/clock'],
                             '-p', 'use_sim_time:=true')
    assert code == 0, err
    js = []
    with (bag / 'sim_0.mcap').open('rb') as f:
        for _, _, message in make_reader(f).iter_messages(topics=['/joint_states']):
            js.append(message.log_time)
    assert len(js) == TICKS
    sim = np.array(js) * 1e-9
    ticks = np.arange(TICKS) * 0.01
    assert np.all(np.diff(sim) >= 0) and sim[-1] <= ticks[-1] + 1e-9   # never past /clock
    # each tick's joint state logged at that tick's /clock (or the one before it: the
    # recorder takes /clock after joint_states), a few ticks late at most under load
    late = ticks - sim
    assert np.median(late) <= 0.011 and np.percentile(late, 95) < 0.1, late


def test_without_ament_prefix_path_the_definitions_are_still_found(
        tmp_path, rclpy_context, ros_env):
    # the PyPI wheels set no AMENT_PREFIX_PATH: the installed message packages' own share
    env = {k: v for k, v in ros_env.items() if k != 'AMENT_PREFIX_PATH'}
    bag = tmp_path / 'rec'
    pubs = Publishers(rclpy_context)
    code, err = record_ticks(env, bag, pubs, ['joint_states', 'actuator_currents'])
    assert code == 0, err
    assert 'no message definition' not in err
    from ipmc_motor_ros.bag import BagReader
    with BagReader(bag) as reader:
        assert {t: i.message_count for t, i in reader.topics.items()} == {
            '/joint_states': TICKS, '/actuator_currents': TICKS}


def test_a_recorder_that_can_record_none_of_its_topics_fails(tmp_path, ros_env):
    # every definition lookup fails (an empty search path): exit 1 naming why, not 0
    env = dict(ros_env, AMENT_PREFIX_PATH='')
    code = (
        'import sys, ipmc_motor_ros.bag.msgdefs as m\n'
        'm.default_search_path = lambda: []\n'
        'import ipmc_motor_ros.nodes.recorder_node as r\n'
        'sys.exit(r.main())\n')
    import rclpy
    from rclpy.node import Node  # noqa: F401 (the publisher below is this test's)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=int(ros_env['ROS_DOMAIN_ID']))
    node = rclpy.create_node('none_publisher', context=ctx)
    from sensor_msgs.msg import JointState
    pub = node.create_publisher(JointState, 'joint_states', 10)
    try:
        proc = subprocess.run(
            [sys.executable, '-c', code, '--ros-args', '-p',
             f'output:={tmp_path / "rec"}', '-p', 'topics:=[joint_states]', '-p',
             'discovery_period:=0.05', '-p', 'max_duration:=20.0'],
            env=env, cwd=REPO, capture_output=True, text=True, timeout=60)
    finally:
        pub.destroy()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    assert proc.returncode == 1, proc.stderr[-2000:]
    assert 'cannot record any of its topics' in proc.stderr


def test_parameter_changes_are_recorded_by_default(tmp_path, rclpy_context, ros_env):
    # a fault injected with ros2 param set is in the bag: /parameter_events by default
    import rclpy
    from rclpy.parameter import Parameter
    bag = tmp_path / 'params'
    node = rclpy.create_node('sim_node', context=rclpy_context)
    node.declare_parameter('fault.ipmc_2.open_circuit', False)
    ex = rclpy.executors.SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(node)
    proc = start_recorder(ros_env, bag)
    try:
        events = node._parameter_event_publisher     # (rclpy's: matched, not just known)
        assert wait_until(lambda: events.get_subscription_count() > 0, 30.0,
                          lambda step: ex.spin_once(timeout_sec=step))
        assert node.set_parameters([Parameter('fault.ipmc_2.open_circuit',
                                              value=True)])[0].successful
        assert acked(events)                                       # the recorder has it
    finally:
        try:
            code, _, err = stop(proc)
        finally:
            ex.shutdown()
            node.destroy_node()
    assert code == 0, err
    from ipmc_motor_ros.bag import BagReader
    with BagReader(bag) as r:
        changed = [(p.name, p.value.bool_value) for _, m in r.decoded(['/parameter_events'])
                   for p in m.changed_parameters]
    assert ('fault.ipmc_2.open_circuit', True) in changed, changed
