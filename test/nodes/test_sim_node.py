"""sim_node in-process on a per-test Context: topics, stamps, bad input, parameters, services."""

import math
import subprocess
import sys
import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from node_harness import NodeHarness  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from ipmc_motor_ros.nodes import sim_node  # noqa: E402
from ipmc_motor_ros.ros import conversions as conv  # noqa: E402


class Harness(NodeHarness):
    """The sim node plus a probe node on one executor; waits with deadlines."""

    def __init__(self, ctx, *args):
        self.sim = sim_node.SimNode(context=ctx, cli_args=['--ros-args', *args])
        super().__init__(ctx, self.sim)
        self.got: dict[str, list] = {}
        for topic, typ in (('joint_states', JointState), ('actuator_voltages',
                                                          Float64MultiArray),
                           ('actuator_currents', Float64MultiArray),
                           ('actuator_curvatures', Float64MultiArray),
                           ('actuator_states', JointState), ('encoder', JointState),
                           ('/clock', Clock), ('/diagnostics', DiagnosticArray),
                           ('visualization', MarkerArray)):
            self.got[topic] = []
            self.probe.create_subscription(typ, topic, self.got[topic].append, 50)
        self.cmd = self.probe.create_publisher(Float64MultiArray, 'phase_voltages', 10)

    def diag(self):
        return self.next_diag(self.got['/diagnostics'])

    def send(self, values):
        self.cmd.publish(Float64MultiArray(data=[float(v) for v in values]))

    def wait_applied(self, expected, timeout=5.0):
        """Wait until the published actuator_voltages equal ``expected``; return its index."""
        got = self.got['actuator_voltages']
        self.until(lambda: got and np.allclose(got[-1].data, expected), timeout,
                   f'actuator_voltages == {expected}')
        return len(got) - 1


def sim_args(*args):
    return pytest.mark.parametrize('harness', [args], indirect=True)


@pytest.fixture
def harness(rclpy_context, request):
    """Yield the harness; ``sim_args`` gives the sim's --ros-args."""
    h = Harness(rclpy_context, *getattr(request, 'param', ()))
    yield h
    h.close()


def test_help_exits_zero_without_ros():
    out = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.nodes.sim_node', '--help'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for word in ('real_time_factor', 'command_timeout', 'joint_states', 'phase_voltages',
                 '~/reset', 'read-only'):
        assert word in out.stdout


@sim_args('-p', 'real_time_factor:=2.0', '-p', 'visualization_rate:=50.0')
def test_topics_one_stamp_per_tick_and_clock(harness):
    h = harness
    h.until(lambda: len(h.got['joint_states']) >= 30 and h.got['visualization'], 20.0,
            'state topics')
    js = h.got['joint_states'][10]
    assert list(js.name) == ['rotor_joint']
    assert all(math.isfinite(v) for v in (*js.position, *js.velocity, *js.effort))
    stamp = conv.time_to_s(js.header.stamp)
    # the tick's other topics carry the same stamp; /clock carries it too (sim time)
    for topic in ('actuator_states', 'encoder'):
        stamps = {conv.time_to_s(m.header.stamp) for m in h.got[topic]}
        assert stamp in stamps, topic
    clocks = [conv.time_to_s(c.clock) for c in h.got['/clock']]
    assert stamp in clocks
    assert all(b > a for a, b in zip(clocks, clocks[1:]))           # monotonic
    # one per 100 Hz tick (the first ones may go out before the probe has matched)
    ticks = np.diff(clocks) / 0.01
    assert np.allclose(ticks, np.round(ticks)) and np.median(ticks) == pytest.approx(1.0)
    act = h.got['actuator_states'][-1]
    assert list(act.name) == ['ipmc_1', 'ipmc_2', 'ipmc_3', 'ipmc_4']
    arr = h.got['actuator_currents'][-1]
    assert arr.layout.dim[0].label == 'actuator' and arr.layout.dim[0].size == 4
    markers = h.got['visualization'][-1].markers
    assert len(markers) == 5 and all(len(m.points) > 0 for m in markers)
    from visualization_msgs.msg import Marker
    rotor, strips = markers[0], markers[1:]
    assert rotor.type == Marker.TRIANGLE_LIST and len(rotor.points) % 3 == 0
    # default view: each strip's FEM mid-line from clamp to tip
    assert all(m.type == Marker.LINE_STRIP and len(m.points) == 13 for m in strips)
    assert all(m.scale.x > 0 for m in strips)


@sim_args('-p', 'real_time_factor:=2.0', '-p', 'command_timeout:=0.0')
def test_bad_commands_rejected_counted_last_good_kept(harness):
    h = harness
    good = [1.0, -1.0, -1.0, 1.0]
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    h.send(good)
    first = h.wait_applied(good)
    bad = [[math.nan, 0, 0, 0], [0, math.inf, 0, 0], [1.0, 2.0, 3.0],
           [0.0, 0.0, 0.0, 11.0]]
    for b in bad:
        h.send(b)
    h.until(lambda: h.sim.commands_rejected == 4, 5.0, 'the rejections')
    got = h.got['actuator_voltages']
    n = len(got)
    h.until(lambda: len(got) > n + 10, 5.0, 'ten more ticks')
    # the last good command stayed applied through every tick since
    assert all(np.allclose(m.data, good) for m in got[first:])
    level, message, values = h.diag()
    assert values['commands_rejected'] == '4'
    assert values['rejected_nonfinite'] == '2'
    assert values['rejected_length'] == '1'
    assert values['rejected_range'] == '1'
    assert 'reject_voltage' in values['last_rejection']
    n = len(h.got['joint_states'])
    h.until(lambda: len(h.got['joint_states']) > n + 5, 5.0, 'the node to keep running')


@sim_args('-p', 'real_time_factor:=2.0', '-p', 'command_timeout:=0.0')
def test_over_max_voltage_is_saturated_not_rejected(harness):
    h = harness
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    h.send([3.0, -3.0, 0.0, 0.0])
    h.wait_applied([2.5, -2.5, 0.0, 0.0])
    level, message, values = h.diag()
    assert values['voltage_saturated'] == 'true' and level == conv.DIAG_WARN
    assert 'saturated' in message
    # the contact is reported: the strips, driven at the 2.5 V limit, never enter the rotor
    assert 0.0 <= float(values['deepest_penetration_m']) < 1e-6
    assert 0.0 <= float(values['penetration_m']) <= float(values['deepest_penetration_m'])
    assert values['contact_solver_failures'] == '0'
    assert 'contact' not in message
    assert 0.0 <= float(values['peak_compression_euler_ratio']) < 1.0
    assert 'Euler' not in message
    assert 0.0 <= float(values['peak_stretch_m']) < 1e-5
    assert 0.0 < float(values['peak_surface_strain']) < float(values['surface_strain_limit'])
    assert 'strain' not in message


@sim_args('-p', 'command_timeout:=0.3')
def test_watchdog_zeroes_voltages_and_warns(harness):
    h = harness
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    h.send([1.0, -1.0, -1.0, 1.0])
    h.wait_applied([1.0, -1.0, -1.0, 1.0])
    h.until(lambda: not np.any(np.asarray(h.got['actuator_voltages'][-1].data)), 3.0,
            'the watchdog')
    level, message, values = h.diag()
    assert level == conv.DIAG_WARN and values['watchdog'] == 'timed out'
    assert 'watchdog' in message
    # the sim's own account: tripped at the first tick past command_timeout, not before
    # (10 ms ticks; the margin is for a stalled process on a loaded machine, whose late
    # catch-up ticks see a larger age)
    assert 0.3 < float(values['watchdog_trip_age_s']) < 0.3 + 1.5


def test_parameter_changes_validated(harness):
    h = harness
    sim = h.sim

    def refused(name, value):
        res = sim.set_parameters([Parameter(name, value=value)])[0]
        assert not res.successful, (name, value)
        return res.reason

    assert 'range' in refused('publish_rate', 0.0)
    assert 'integer multiple' in refused('publish_rate', 30.0)
    assert 'not found' in refused('model_config', '/nonexistent/motor.yaml')
    assert 'read' in refused('actuator_names', ['a', 'b', 'c', 'd']).lower()
    assert 'must be >= max_voltage' in refused('reject_voltage', 2.0)
    assert sim.get_parameter('publish_rate').value == 100.0     # unchanged
    assert sim.simulator.config.name == 'paper_stepping'              # model kept
    ok = sim.set_parameters([Parameter('load_torque', value=1e-5)])[0]
    assert ok.successful and sim.simulator.load_torque_nm == 1e-5
    ok = sim.set_parameters([Parameter('publish_rate', value=50.0)])[0]
    assert ok.successful and sim.substeps == 20
    level, message, values = h.diag()
    assert int(values['parameters_refused']) == 5   # rclpy's range/read-only refusals too
    assert float(values['load_torque_nm']) == 1e-5


@sim_args('-p', 'real_time_factor:=2.0', '-p', 'command_timeout:=0.0')
def test_reset_and_pause_services(harness):
    h = harness
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    h.send([1.0, -1.0, -1.0, 1.0])
    h.wait_applied([1.0, -1.0, -1.0, 1.0])
    h.until(lambda: h.sim.sim_time_s > 1.0, 20.0, 'one simulated second')
    pause = h.probe.create_client(SetBool, 'sim_node/pause')
    reset = h.probe.create_client(Trigger, 'sim_node/reset')

    def call(client, req):
        assert client.wait_for_service(timeout_sec=5.0)
        fut = client.call_async(req)
        h.until(fut.done, 5.0, 'the service response')
        return fut.result()

    assert call(pause, SetBool.Request(data=True)).success
    t_paused = h.sim.sim_time_s
    ticks = h.sim.ticks_published
    level, message, values = h.diag()                     # up to a second passes, paused
    assert values['paused'] == 'true' and 'paused' in message
    assert h.sim.sim_time_s == t_paused and h.sim.ticks_published == ticks
    assert call(pause, SetBool.Request(data=False)).message == 'running'
    h.until(lambda: h.sim.sim_time_s > t_paused + 0.1, 5.0, 'resume')
    before = h.sim.sim_time_s
    curv_before = np.abs(np.asarray(h.sim.simulator.state.curvature_1pm)).max()
    assert curv_before > 0.0
    res = call(reset, Trigger.Request())
    assert res.success and 'reset' in res.message
    assert h.sim.sim_time_s >= before                     # the clock never goes back
    assert np.abs(np.asarray(h.sim.simulator.state.curvature_1pm)).max() < curv_before


@sim_args('-p', 'model_config:=paper_literal', '-p', 'real_time_factor:=0.0',
          '-p', 'command_timeout:=0.0')
def test_a_strip_beyond_its_euler_load_is_a_warning(harness):
    # paper_literal's stage-1 voltages wedge a tip between a flank and the ring: the strip
    # carries more than its Euler load and buckles (in its plane, which the model shows):
    # a state to be told of
    h = harness
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    h.send([1.0, -1.0, -1.0, 1.0])
    h.wait_applied([1.0, -1.0, -1.0, 1.0])

    deadline = time.monotonic() + 30.0
    while True:
        level, message, values = h.diag()
        if float(values['peak_compression_euler_ratio']) > 1.0:
            break
        assert time.monotonic() < deadline, 'no compression beyond the Euler load in 30 s'
    assert level == conv.DIAG_WARN and 'Euler load' in message


def test_clock_is_advertised_only_while_published(harness):
    # at real_time_factor 1 the stamps are the wall clock: no /clock publisher (a
    # use_sim_time node would wait for it forever); off the wall clock, there is one
    h = harness
    h.until(lambda: h.got['joint_states'], 5.0, 'the node to run')
    assert h.probe.count_publishers('/clock') == 0
    assert h.sim.set_parameters([Parameter('real_time_factor', value=2.0)])[0].successful
    h.until(lambda: h.probe.count_publishers('/clock') == 1, 5.0, 'a /clock publisher')
    n = len(h.got['/clock'])
    h.until(lambda: len(h.got['/clock']) > n + 5, 5.0, '/clock messages')
    assert h.sim.set_parameters([Parameter('real_time_factor', value=1.0)])[0].successful
    h.until(lambda: h.probe.count_publishers('/clock') == 0, 5.0, 'no /clock publisher')


@sim_args('-r', '__ns:=/motor1')
def test_diagnostics_are_named_by_the_fully_qualified_node(harness):
    # two motors in two namespaces must not overwrite each other's status on /diagnostics
    level, message, values = harness.diag()
    status = harness.got['/diagnostics'][-1].status[0]
    assert status.name == '/motor1/sim_node: motor simulation'


def test_a_shipped_style_params_file_applies_under_a_namespace(rclpy_context, tmp_path):
    # the shipped files are keyed /**/sim_node: a copy given with --params-file reaches a
    # sim_node in any namespace (keyed sim_node: rcl ignored it under /motor1)
    from ipmc_motor_ros.settings.files import shipped_params_path
    text = shipped_params_path('sim_node').read_text()
    assert '\n/**/sim_node:\n' in text
    path = tmp_path / 'sim.yaml'
    path.write_text(text.replace('publish_rate: 100.0', 'publish_rate: 50.0'))
    node = sim_node.SimNode(context=rclpy_context, cli_args=[
        '--ros-args', '-r', '__ns:=/motor1', '--params-file', str(path)])
    try:
        assert node.get_fully_qualified_name() == '/motor1/sim_node'
        assert node.get_parameter('publish_rate').value == 50.0
    finally:
        node.destroy_node()


def test_robot_description_is_latched_and_matches_joint_states_and_markers(harness):
    import io

    import yourdfpy
    from std_msgs.msg import String

    from ipmc_motor_ros.ros.qos import LATCHED
    got = []
    # a late subscriber (transient local) still gets the one message
    harness.until(lambda: harness.got['joint_states'], 10.0, 'joint_states')
    harness.probe.create_subscription(String, 'robot_description', got.append, LATCHED)
    harness.until(lambda: got, 10.0, 'robot_description')
    robot = yourdfpy.URDF.load(io.StringIO(got[0].data), load_meshes=False)
    assert robot.validate()
    assert set(harness.got['joint_states'][-1].name) <= set(robot.actuated_joint_names)
    markers = harness.got['visualization']
    harness.until(lambda: markers, 10.0, 'markers')
    assert {m.header.frame_id for m in markers[-1].markers} == {robot.base_link}


def test_wait_for_subscribers_holds_t0_until_a_recorder_subscribes(rclpy_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    sim = sim_node.SimNode(context=rclpy_context, cli_args=[
        '--ros-args', '-p', 'wait_for_subscribers:=30.0', '-p', 'visualization_rate:=0.0'])
    probe = Node('recorder_like', context=rclpy_context)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(sim)
    ex.add_node(probe)

    def spin_for(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.02)
    try:
        spin_for(0.5)
        assert sim.sim_time_s == 0.0                 # held: nobody records yet
        got = []
        probe.create_subscription(JointState, 'joint_states', got.append, 100)
        for topic in ('actuator_currents', 'actuator_curvatures', 'actuator_voltages'):
            probe.create_subscription(Float64MultiArray, topic, lambda m: None, 10)
        probe.create_subscription(JointState, 'actuator_states', lambda m: None, 10)
        spin_for(0.5)
        assert sim.sim_time_s == 0.0                 # one topic (encoder) still without
        probe.create_subscription(JointState, 'encoder', lambda m: None, 10)
        deadline = time.monotonic() + 10.0
        while not got and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.02)
        assert got, 'no joint_states after every topic had a subscriber'
        assert 0.0 < sim.sim_time_s < 1.0            # the run from its start
    finally:
        ex.shutdown()
        sim.destroy_node()
        probe.destroy_node()


def test_the_physics_rate_range_ends_are_accepted(harness):
    h = harness
    rng = h.sim.describe_parameter('physics_rate').floating_point_range[0]
    assert (rng.from_value, rng.to_value) == (100.0, 100000.0)
    for rate in (100000.0, 100.0):
        res = h.sim.set_parameters([Parameter('physics_rate', value=rate)])[0]
        assert res.successful, res.reason
        n = len(h.got['joint_states'])
        h.until(lambda n=n: len(h.got['joint_states']) > n + 3, 10.0, f'ticks at {rate} Hz')
    assert h.sim.substeps == 1


def test_the_load_torque_range_is_the_models_blocking_torque(harness):
    from ipmc_motor_ros.model.scales import load_torque_limit_nm
    h = harness
    limit = load_torque_limit_nm(h.sim.simulator.config)
    rng = h.sim.describe_parameter('load_torque').floating_point_range[0]
    assert (rng.from_value, rng.to_value) == (-limit, limit)
    res = h.sim.set_parameters([Parameter('load_torque', value=1.5 * limit)])[0]
    assert not res.successful                     # rclpy's range check, from the model
    res = h.sim.set_parameters([Parameter('load_torque', value=0.5 * limit)])[0]
    assert res.successful and h.sim.simulator.load_torque_nm == 0.5 * limit


@sim_args('-p', 'command_timeout:=0.0')
def test_a_load_that_turns_the_rotor_its_way_is_a_back_driven_warning(harness):
    from ipmc_motor_ros.model.scales import load_torque_limit_nm
    h = harness
    limit = load_torque_limit_nm(h.sim.simulator.config)
    assert h.sim.set_parameters([Parameter('load_torque', value=0.3 * limit)])[0].successful
    h.send([0.0, 0.0, 0.0, 0.0])                 # strips straight: nothing holds the load

    def warned():
        d = h.got['/diagnostics']
        return d and 'back-driven' in d[-1].status[0].message
    h.until(warned, 15.0, 'the back-driven WARN')
    status = h.got['/diagnostics'][-1].status[0]
    assert conv.level_of(status) == conv.DIAG_WARN
    values = {kv.key: kv.value for kv in status.values}
    assert float(values['rotation_with_load_rad']) >= h.sim.simulator.config.stage_angle_rad


@sim_args('-p', 'command_timeout:=0.0')
def test_an_implausible_state_stops_the_physics_until_reset(harness):
    # the detection is model/scales' (tested there); here the node's reaction to it
    from ipmc_motor_ros.model.scales import StateLimits
    h = harness
    h.until(lambda: len(h.got['joint_states']) > 5, 10.0, 'joint_states')
    h.send([1.0, -1.0, -1.0, 1.0])
    h.sim._run.limits = StateLimits(max_speed_radps=1e-12, max_tip_deflection_m=1.0)
    h.until(lambda: h.sim._run.stopped, 10.0, 'the stop')
    assert h.sim._run.stopped.startswith('rotor speed')
    h.until(lambda: h.got['/diagnostics'] and conv.level_of(
        h.got['/diagnostics'][-1].status[0]) == conv.DIAG_ERROR, 5.0, 'ERROR diagnostics')
    st = h.got['/diagnostics'][-1].status[0]
    assert st.message.startswith('physics stopped: rotor speed')
    n = len(h.got['joint_states'])
    t = h.sim.sim_time_s
    h.until(lambda: h.got['/diagnostics'] and len(h.got['/diagnostics']) > 3, 5.0, 'time')
    assert len(h.got['joint_states']) == n and h.sim.sim_time_s == t   # nothing after
    reset = h.probe.create_client(Trigger, 'sim_node/reset')
    assert reset.wait_for_service(timeout_sec=5.0)
    fut = reset.call_async(Trigger.Request())
    h.until(fut.done, 5.0, 'reset')
    assert fut.result().success and h.sim._run.stopped == ''
    h.until(lambda: len(h.got['joint_states']) > n + 5, 5.0, 'joint_states again')


@sim_args('-p', 'joint_prefix:=m1_', '-p', 'visualization_rate:=20.0')
def test_a_joint_prefix_names_the_joint_the_description_and_the_markers(harness):
    import yourdfpy
    from std_msgs.msg import String

    from ipmc_motor_ros.ros.qos import LATCHED
    h = harness
    desc = []
    h.probe.create_subscription(String, 'robot_description', desc.append, LATCHED)
    h.until(lambda: desc and h.got['joint_states'] and h.got['encoder']
            and h.got['visualization'], 10.0, 'the description, state and markers')
    robot = yourdfpy.URDF.load(__import__('io').StringIO(desc[-1].data),
                               load_meshes=False, build_scene_graph=True)
    assert robot.base_link == 'm1_motor' and 'm1_rotor_joint' in robot.joint_map
    assert list(h.got['joint_states'][-1].name) == ['m1_rotor_joint']
    assert list(h.got['encoder'][-1].name) == ['m1_rotor_joint']
    assert {m.header.frame_id for m in h.got['visualization'][-1].markers} == {'m1_motor'}


@sim_args('-p', 'command_timeout:=0.0', '-p', 'fault.ipmc_4.short_circuit:=true')
def test_faults_are_parameters_set_at_start_and_at_run_time(harness):
    h = harness
    sim = h.sim
    c = sim.simulator.config.actuator.constants
    r = c.electrode_resistance_ohm                  # a short bridges the electrodes: U / Ra
    assert sim.simulator.faults.actuator(3).short_circuit          # from the command line
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    h.send([1.0, 1.0, 1.0, 1.0])
    h.wait_applied([1.0, 1.0, 1.0, 1.0])
    cur = h.got['actuator_currents']
    h.until(lambda: cur and abs(cur[-1].data[3] - 1.0 / r) < 1e-12, 5.0, 'U / Ra in the short')
    level, message, values = h.diag()
    assert level == conv.DIAG_WARN and 'faults injected: ipmc_4: short circuit' in message
    # at run time: open actuator 1, drop the encoder out
    res = sim.set_parameters([Parameter('fault.ipmc_1.open_circuit', value=True),
                              Parameter('fault.encoder_dropout', value=True)])
    assert all(x.successful for x in res), res
    h.until(lambda: cur and cur[-1].data[0] == 0.0, 5.0, 'no current in the open strip')
    h.got['encoder'].clear()
    n = len(h.got['joint_states'])
    h.until(lambda: len(h.got['joint_states']) > n + 20, 5.0, 'state ticks')
    assert not h.got['encoder']                                     # dropped out
    level, message, values = h.diag()
    assert 'ipmc_1: open circuit' in values['faults_injected']
    assert 'encoder: dropout' in values['faults_injected']
    # refused: open and short together, an out-of-range factor; the node runs on
    res = sim.set_parameters([Parameter('fault.ipmc_4.open_circuit', value=True)])[0]
    assert not res.successful and 'open or shorted, not both' in res.reason
    res = sim.set_parameters([Parameter('fault.ipmc_2.resistance_factor', value=0.0)])[0]
    assert not res.successful
    assert not sim.simulator.faults.actuator(3).open_circuit
    # cleared: healthy again, the encoder back
    res = sim.set_parameters([Parameter('fault.ipmc_1.open_circuit', value=False),
                              Parameter('fault.ipmc_4.short_circuit', value=False),
                              Parameter('fault.encoder_dropout', value=False)])
    assert all(x.successful for x in res)
    h.until(lambda: h.got['encoder'], 5.0, 'the encoder back')
    assert sim.simulator.faults.describe() == ''


@sim_args('-p', 'command_timeout:=0.0', '-p', 'fault.command_delay:=0.3')
def test_a_command_delay_holds_the_last_command_for_the_delay(harness):
    h = harness
    h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
    volts = h.got['actuator_voltages']
    # the simulated times at which the command arrived and at which a tick first applied it
    # (read inside the node: the probe's own delays on a loaded host do not enter)
    arrived, applied = [], []
    commands = h.sim._commands
    send, apply = commands.inputs.delay.send, commands.applied

    def on_send(t, cmd):
        arrived.append(t)
        send(t, cmd)

    def on_apply(*args):
        out = apply(*args)
        if not applied and np.allclose(commands.last, 0.5):
            applied.append(h.sim.sim_time_s)
        return out

    commands.inputs.delay.send, commands.applied = on_send, on_apply
    h.send([0.5, 0.5, 0.5, 0.5])
    h.wait_applied([0.5, 0.5, 0.5, 0.5])
    # the first tick that applied it came 0.3 s (simulated) after it arrived: within a tick
    tick_s = 1.0 / h.sim.get_parameter('publish_rate').value
    assert len(arrived) == 1 and len(applied) == 1, (arrived, applied)
    # (1e-9: simulated time is a sum of steps, 30 ticks may come out a rounding under 0.3)
    assert 0.3 - 1e-9 <= applied[0] - arrived[0] <= 0.3 + tick_s + 1e-9, (arrived, applied)
    assert volts[0].data[0] == 0.0


def test_an_unknown_fault_parameter_is_named(rclpy_context, capfd):
    h = Harness(rclpy_context, '-p', 'fault.ipmc_9.stuck:=true')
    try:
        assert not h.sim.simulator.faults.describe()
    finally:
        h.close()
    assert "unknown parameter override(s) ['fault.ipmc_9.stuck']" in capfd.readouterr().err


def test_faults_from_a_nested_params_file_and_the_rest_at_run_time(rclpy_context, tmp_path):
    path = tmp_path / 'faults.yaml'
    path.write_text('sim_node:\n  ros__parameters:\n    command_timeout: 0.0\n'
                    '    fault:\n      ipmc_2:\n        resistance_factor: 4.0\n'
                    '        dehydration_rate: 0.05\n      encoder_noise: 3.0\n')
    h = Harness(rclpy_context, '--params-file', str(path))
    try:
        f = h.sim.simulator.faults
        assert f.actuator(1).resistance_factor == 4.0
        assert f.actuator(1).dehydration_rate_per_s == 0.05
        assert f.encoder.extra_noise_counts == 3.0
        # at run time: stuck and a frozen encoder
        res = h.sim.set_parameters([Parameter('fault.ipmc_3.stuck', value=True),
                                    Parameter('fault.encoder_frozen', value=True),
                                    Parameter('fault.encoder_noise', value=0.0)])
        assert all(x.successful for x in res), res
        assert h.sim.simulator.faults.actuator(2).stuck
        h.until(lambda: h.cmd.get_subscription_count() > 0, 5.0, 'the sim to subscribe')
        h.send([1.0, -1.0, -1.0, 1.0])
        enc, act = h.got['encoder'], h.got['actuator_states']
        h.until(lambda: len(enc) > 5 and len(act) > 5, 5.0, 'encoder and actuator states')
        n = len(enc)
        h.until(lambda: len(enc) > n + 50, 5.0, 'half a second of encoder')
        assert len({m.position[0] for m in enc[n:]}) == 1            # frozen
        assert len({m.position[2] for m in act[-50:]}) == 1          # ipmc_3 does not move
        level, message, values = h.diag()
        assert 'ipmc_2: electrode resistance x4, drying at 0.05/s' in values['faults_injected']
        assert 'ipmc_3: stuck' in values['faults_injected']
        assert 0.0 < float(values['hydration'].split()[1]) < 1.0       # drying
    finally:
        h.close()


def test_an_actuator_yaml_is_a_model_config(rclpy_context, tmp_path):
    # what ipmc-motor identify writes: the default motor with that strip
    import yaml

    from ipmc_motor_ros.model import actuator as act
    data = yaml.safe_load(act.default_config_path().read_text())
    data['constants']['electrode_resistance_ohm'] = 21.0
    path = tmp_path / 'my_strip.yaml'
    path.write_text(yaml.safe_dump(data))
    h = Harness(rclpy_context, '-p', f'model_config:={path}')
    try:
        cfg = h.sim.simulator.config
        assert cfg.name == 'paper_stepping+my_strip'
        assert cfg.actuator.constants.electrode_resistance_ohm == 21.0
        h.until(lambda: h.got['joint_states'], 5.0, 'joint_states')
    finally:
        h.close()
