"""sim_node's start hold (wait_for_subscribers), judged on graphs written by the test."""

from ipmc_motor_ros.ros.start_hold import StartHold

TOPICS = ('joint_states', 'actuator_states', 'encoder', 'actuator_currents')


def graph(readers, matched=True, **extra):
    g = {t: (set(readers), matched) for t in TOPICS}
    g.update(extra)
    return g


def test_off_never_holds():
    hold = StartHold(0.0)
    hold.arm(0.0)
    assert hold.judge(0.0, graph([])) == (False, '', '')


def test_held_until_one_node_reads_every_state_topic():
    hold = StartHold(5.0)
    assert hold.judge(0.0, graph([])) == (False, '', '')         # not armed yet: running
    hold.arm(10.0)
    assert hold.judge(10.1, graph([]))[0]
    # robot_state_publisher on joint_states alone, a driver on encoder alone: still held
    g = graph([], joint_states=({'/robot_state_publisher'}, True),
              encoder=({'/driver_node'}, True))
    assert hold.judge(11.0, g)[0]
    # the recorder on everything, but one writer has not matched it yet: held
    assert hold.judge(11.5, graph(['/recorder_node'], matched=False))[0]
    held, level, line = hold.judge(12.0, graph(['/recorder_node', '/x']))
    assert not held and level == 'info' and line.startswith('/recorder_node, /x subscribes')
    hold.arm(13.0)                                # armed once: a second activate runs at once
    assert hold.judge(13.0, graph([])) == (False, '', '')


def test_the_wait_runs_out_and_names_the_topics_nobody_reads():
    hold = StartHold(2.0)
    hold.arm(0.0)
    g = graph([], joint_states=({'/rsp'}, True))
    assert hold.judge(1.99, g)[0]
    held, level, line = hold.judge(2.0, g)
    assert not held and level == 'warn'
    assert 'after wait_for_subscribers 2 s' in line
    assert '(none on actuator_currents, actuator_states, encoder)' in line
