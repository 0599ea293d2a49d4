"""Which topics recorder_node's discovery subscribes to (no graph needed)."""

from ipmc_motor_ros.ros.bag_receive import candidates

GRAPH = {'/joint_states': ['sensor_msgs/msg/JointState'], '/rosout': ['rcl_interfaces/msg/Log'],
         '/parameter_events': ['rcl_interfaces/msg/ParameterEvent'],
         '/_hidden/x': ['std_msgs/msg/String'], '/clock': ['rosgraph_msgs/msg/Clock']}


def test_all_topics_leaves_out_the_logs_parameter_events_and_hidden_ones():
    assert candidates(GRAPH, None, set()) == ['/joint_states', '/clock']
    assert candidates(GRAPH, None, {'/clock'}) == ['/joint_states']


def test_named_topics_are_taken_once_they_have_a_type_on_the_graph():
    assert candidates(GRAPH, ['/encoder', '/joint_states'], set()) == ['/joint_states']
    assert candidates(GRAPH, ['/rosout'], set()) == ['/rosout']      # (asked for: recorded)
    assert candidates(GRAPH, ['/joint_states'], {'/joint_states'}) == []


class _Handle:
    def __init__(self, got):
        self.got = list(got)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def take_message(self, msg_type, raw):
        return self.got.pop(0) if self.got else None


def _sub(topic, msg_type, got):
    from types import SimpleNamespace
    return SimpleNamespace(handle=_Handle(got), msg_type=msg_type, topic_name=topic)


def test_a_drain_logs_under_sim_time_at_the_clock_received_before_each_message():
    # a drain taken late: every message waited in its reader. Each is logged at the newest
    # /clock received before it; one the rmw gave no receive time (0) by its source time,
    # never by the time of the drain (which would log it at the drain's newest clock)
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from ipmc_motor_ros.ros.bag_receive import drain
    from ipmc_motor_ros.ros.log_time import LogTimes

    def clock(sim_s, received_ns):
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = int(sim_s), int(round(sim_s % 1 * 1e9))
        return serialize_message(msg), {'received_timestamp': received_ns,
                                        'source_timestamp': received_ns - 1000}

    ms = 1_000_000
    clocks = _sub('/clock', Clock, [clock(0.0, 100 * ms), clock(5.0, 300 * ms),
                                     clock(7.5, 400 * ms)])
    states = _sub('/joint_states', JointState, [
        (b'a', {'received_timestamp': 150 * ms, 'source_timestamp': 149 * ms}),
        (b'b', {'received_timestamp': 0, 'source_timestamp': 310 * ms})])
    written = []
    n = drain([(clocks, 0), (states, 1)], None, True, LogTimes(),
              lambda tid, data, log, pub, seq: written.append((tid, data, log)),
              lambda: 10**12)
    assert n == 5
    assert [(d, log) for tid, d, log in written if tid == 1] == [(b'a', 0), (b'b', 5 * 10**9)]


def test_a_drain_notes_each_topics_newest_source_time():
    from ipmc_motor_ros.ros.bag_receive import drain
    from ipmc_motor_ros.ros.log_time import LogTimes

    a = _sub('/a', None, [(b'1', {'received_timestamp': 5, 'source_timestamp': 4}),
                          (b'2', {'received_timestamp': 9, 'source_timestamp': 8})])
    b = _sub('/b', None, [(b'3', {'received_timestamp': 7})])       # (no source time)
    newest, counts = {1: 3}, {}
    n = drain([(a, 1), (b, 2)], None, False, LogTimes(), lambda *m: None, lambda: 0, newest,
              counts)
    assert n == 3 and newest == {1: 8}
    assert counts == {1: 2, 2: 1}        # (what was heard, with or without a source time)


def test_the_final_drain_ends_when_each_topic_is_past_the_stop_or_silent():
    # a topic of one writer is caught up at its first message sent at or after the stop (in
    # order: all it sent before came before it); one of several writers, or a silent one,
    # after quiet
    from ipmc_motor_ros.ros.bag_receive import caught_up

    stop = 1_000
    one = [1, 2]
    assert not caught_up([1, 2], stop, {1: 1_000, 2: 999}, {1: 0.0, 2: 0.0}, 0.2, one)
    assert caught_up([1, 2], stop, {1: 1_000, 2: 999}, {1: 0.0, 2: 0.2}, 0.2, one)
    assert caught_up([1, 2], stop, {1: 1_001, 2: 1_000}, {}, 0.2, one)
    assert not caught_up([1, 2], stop, {1: 1_001}, {2: 0.1}, 0.2, one)   # 2: nothing yet
    # two writers on topic 2: one's message after the stop says nothing of the other's
    assert not caught_up([1, 2], stop, {1: 1_001, 2: 1_001}, {2: 0.0}, 0.2, [1])
    assert caught_up([1, 2], stop, {1: 1_001, 2: 1_001}, {2: 0.2}, 0.2, [1])
    assert caught_up([], stop, {}, {}, 0.2)
