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
