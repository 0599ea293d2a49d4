"""The managed nodes: every transition through the lifecycle services, and their outputs.

What each state publishes, what cleanup releases, what a second configure reads.
"""

import re
import time

import numpy as np
import pytest

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from lifecycle_msgs.msg import State, Transition  # noqa: E402
from lifecycle_msgs.srv import ChangeState, GetState  # noqa: E402
from motor_yaml import motor_yaml  # noqa: E402
from node_harness import NodeHarness  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from ipmc_motor_ros.nodes.driver_node import DriverNode  # noqa: E402
from ipmc_motor_ros.nodes.sim_node import SimNode  # noqa: E402


class Stack(NodeHarness):
    """Both managed nodes and a probe on one executor; lifecycle service clients."""

    def __init__(self, ctx):
        ns = '/lifecycle_test'          # apart from any other node of the domain
        self.sim = SimNode(autostart=False, context=ctx, namespace=ns, cli_args=[
            '--ros-args', '-p', 'visualization_rate:=0.0', '-p', 'command_timeout:=0.0'])
        super().__init__(ctx, self.sim, namespace=ns)
        self.drv = DriverNode(autostart=False, context=ctx, namespace=ns)
        self.ex.add_node(self.drv)
        self.js, self.volts = [], []
        self.diag = {'sim_node': [], 'driver_node': []}     # their status levels, in order
        self.probe.create_subscription(JointState, 'joint_states', self.js.append, 50)
        self.probe.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
        self.probe.create_subscription(Float64MultiArray, 'phase_voltages',
                                       self.volts.append, 50)
        self.change = {n: self.probe.create_client(ChangeState, f'{ns}/{n}/change_state')
                       for n in ('sim_node', 'driver_node')}
        self.get = {n: self.probe.create_client(GetState, f'{ns}/{n}/get_state')
                    for n in ('sim_node', 'driver_node')}

    def _on_diag(self, msg):
        for st in msg.status:
            for node, seen in self.diag.items():
                if st.name.startswith(f'/lifecycle_test/{node}:'):
                    seen.append(st)

    def observe(self, seconds, stores=(), nodes=()):
        """Return what came in one window of ``seconds``, after what was in flight arrived.

        ``[len(store) for store in stores]`` and ``{node: statuses}`` for ``nodes``. A
        silent state is judged in 1.5 s (its 1 Hz diagnostics would show once), an active
        one in 2.5 s (twice).
        """
        for period in (0.3, seconds):            # drain, then count
            for store in stores:
                store.clear()
            for node in nodes:
                self.diag[node].clear()
            end = time.monotonic() + period
            self.until(lambda e=end: time.monotonic() >= e, period + 5.0, 'quiet period')
        return [len(store) for store in stores], {node: list(self.diag[node]) for node in nodes}

    def call(self, client, request):
        self.until(client.service_is_ready, 10.0, f'{client.srv_name}')
        fut = client.call_async(request)
        self.until(fut.done, 20.0, f'{client.srv_name} answer')
        return fut.result()

    def transition(self, node, tid):
        return self.call(self.change[node], ChangeState.Request(
            transition=Transition(id=tid))).success

    def state(self, node):
        return self.call(self.get[node], GetState.Request()).current_state.id

    def close(self):
        super().close()
        self.drv.destroy_node()


BOTH = ('sim_node', 'driver_node')


@pytest.fixture
def stack(rclpy_context):
    s = Stack(rclpy_context)
    yield s
    s.close()


def test_every_transition_and_what_each_state_publishes(stack):
    s = stack
    # unconfigured: no parameters of ours, no topics
    for node in ('sim_node', 'driver_node'):
        assert s.state(node) == State.PRIMARY_STATE_UNCONFIGURED
    assert not s.sim.has_parameter('publish_rate')
    assert s.probe.count_publishers('joint_states') == 0
    assert s.observe(1.5, [s.js], BOTH) == ([0], {'sim_node': [], 'driver_node': []})
    # configure: model and parameters loaded, topics created, nothing published
    assert s.transition('sim_node', Transition.TRANSITION_CONFIGURE)
    assert s.transition('driver_node', Transition.TRANSITION_CONFIGURE)
    assert s.state('sim_node') == State.PRIMARY_STATE_INACTIVE
    assert s.sim.get_parameter('publish_rate').value == 100.0
    assert s.probe.count_publishers('joint_states') == 1
    assert s.observe(1.5, [s.js, s.volts], BOTH) == ([0, 0], {'sim_node': [], 'driver_node': []})
    # activate: physics and the drive
    assert s.transition('sim_node', Transition.TRANSITION_ACTIVATE)
    assert s.transition('driver_node', Transition.TRANSITION_ACTIVATE)
    assert s.state('driver_node') == State.PRIMARY_STATE_ACTIVE
    s.until(lambda: len(s.js) > 20 and len(s.volts) > 20, 10.0, 'joint_states and volts')
    assert any(np.any(np.asarray(m.data) != 0.0) for m in s.volts)
    _, active = s.observe(2.5, (), BOTH)
    for node in ('sim_node', 'driver_node'):        # active: 1 Hz, named by the full name
        # (the first second after activating may still be slow: the kernels warm up)
        # (the sim may also warn that a starved host kept it below real time, nothing else)
        seen = active[node]
        last = seen[-1] if seen else None
        assert len(seen) >= 2 and (last.level == last.OK or node == 'sim_node' and (
            last.level == last.WARN
            and re.fullmatch(r'real-time factor \S+ < 1', last.message))), \
            [(st.level, st.message) for st in seen]
    t_active = s.js[-1].header.stamp
    # deactivate the driver: 0 V once, then nothing; the sim holds that command
    assert s.transition('driver_node', Transition.TRANSITION_DEACTIVATE)
    s.until(lambda: s.volts and np.all(np.asarray(s.volts[-1].data) == 0.0), 5.0,
            'the 0 V message')
    assert s.observe(1.5, [s.volts], ['driver_node']) == ([0], {'driver_node': []})
    # (inactive: its diagnostics silent, as its topics)
    # deactivate the sim: no physics, nothing published; its clock does not jump after
    assert s.transition('sim_node', Transition.TRANSITION_DEACTIVATE)
    assert s.state('sim_node') == State.PRIMARY_STATE_INACTIVE
    assert s.observe(1.5, [s.js], ['sim_node']) == ([0], {'sim_node': []})
    stopped = s.sim.sim_time_s
    s.js.clear()
    assert s.transition('sim_node', Transition.TRANSITION_ACTIVATE)
    s.until(lambda: len(s.js) > 5, 10.0, 'joint_states again')
    assert s.sim.sim_time_s - stopped < 1.0 and s.js[0].header.stamp.sec >= t_active.sec
    # a run-time change that makes a new timer (publish_rate): cleanup releases it too
    res = s.sim.set_parameters([rclpy.parameter.Parameter('publish_rate', value=200.0)])
    assert res[0].successful, res[0].reason
    # cleanup (from inactive): topics released, parameters kept and read at configure
    assert s.transition('sim_node', Transition.TRANSITION_DEACTIVATE)
    assert s.transition('sim_node', Transition.TRANSITION_CLEANUP)
    assert s.state('sim_node') == State.PRIMARY_STATE_UNCONFIGURED
    s.until(lambda: s.probe.count_publishers('joint_states') == 0, 5.0, 'no publisher')
    res = s.sim.set_parameters([rclpy.parameter.Parameter('publish_rate', value=50.0)])
    assert res[0].successful, res[0].reason
    assert s.sim.get_parameter('publish_rate').value == 50.0
    assert s.transition('sim_node', Transition.TRANSITION_CONFIGURE)
    s.js.clear()
    assert s.transition('sim_node', Transition.TRANSITION_ACTIVATE)
    sim0, ticks0, wall0 = s.sim.sim_time_s, s.sim.ticks_published, time.monotonic()
    s.until(lambda: len(s.js) > 25, 10.0, 'joint_states after a new configure')
    assert s.sim.settings.publish_rate_hz == 50.0, s.sim.settings
    # 50 Hz, as set: each published tick advances the sim by 20 ms (in simulated time: the
    # wall stamps of a loaded host are late by a few ms, and catch-up ticks are stamped at once)
    # and at real_time_factor 1 no faster than the wall clock (a stall only slows it): 25
    # published ticks of 20 ms took at least 0.5 s, where a 100 Hz timer takes 0.25 s
    ticks, wall = s.sim.ticks_published - ticks0, time.monotonic() - wall0
    assert ticks > 25 and (s.sim.sim_time_s - sim0) / ticks == pytest.approx(0.02, rel=1e-6)
    assert s.sim.sim_time_s - sim0 <= wall + 0.05, (s.sim.sim_time_s - sim0, wall)
    # the driver: a new control_rate at run time, cleanup, configure again: one timer
    assert s.transition('driver_node', Transition.TRANSITION_ACTIVATE)
    res = s.drv.set_parameters([rclpy.parameter.Parameter('control_rate', value=50.0)])
    assert res[0].successful, res[0].reason
    assert s.transition('driver_node', Transition.TRANSITION_DEACTIVATE)
    assert s.transition('driver_node', Transition.TRANSITION_CLEANUP)
    assert s.state('driver_node') == State.PRIMARY_STATE_UNCONFIGURED
    assert s.transition('driver_node', Transition.TRANSITION_CONFIGURE)
    assert s.transition('driver_node', Transition.TRANSITION_ACTIVATE)
    s.observe(0.0, [s.volts])
    t0 = time.monotonic()
    s.until(lambda: time.monotonic() - t0 >= 2.0, 10.0, '2 s of phase_voltages')
    # 50 Hz: one timer, not also the old 100 Hz one (which would give ~300 in 2 s; a starved
    # host skips periods, so the count has no firm lower bound)
    timers = [t for t in s.drv.timers if t.timer_period_ns == 20_000_000]
    assert 0 < len(s.volts) <= 120 and len(timers) == 1, (len(s.volts), len(timers))
    assert not [t for t in s.drv.timers if t.timer_period_ns == 10_000_000]
    assert s.transition('driver_node', Transition.TRANSITION_DEACTIVATE)
    # shutdown from active (sim) and from inactive (driver): released, finalized
    assert s.transition('sim_node', Transition.TRANSITION_ACTIVE_SHUTDOWN)
    assert s.transition('driver_node', Transition.TRANSITION_INACTIVE_SHUTDOWN)
    for node in ('sim_node', 'driver_node'):
        assert s.state(node) == State.PRIMARY_STATE_FINALIZED
    s.until(lambda: s.probe.count_publishers('joint_states') == 0
            and s.probe.count_publishers('phase_voltages') == 0, 5.0, 'all released')


def test_a_configure_that_fails_leaves_it_unconfigured(rclpy_context):
    # a build that raises (as one whose shipped model cannot load): FAILURE, nothing left
    node = SimNode(autostart=False, context=rclpy_context)
    try:
        from rclpy.lifecycle import TransitionCallbackReturn
        before = len(list(node.publishers))
        node._build = lambda: (_ for _ in ()).throw(RuntimeError('no model'))
        assert node.on_configure(None) == TransitionCallbackReturn.FAILURE
        assert len(list(node.publishers)) == before
    finally:
        node.destroy_node()


def test_another_model_set_while_unconfigured_gives_its_drive_defaults(tmp_path, stack):
    # the drive parameters still at the model's defaults follow the model configured next;
    # one the user set stays as set
    s = stack
    slow = motor_yaml(tmp_path / 'slow.yaml', lambda d: d['drive'].update(
        amplitude_v=0.8, period_s=20.0))
    assert s.transition('driver_node', Transition.TRANSITION_CONFIGURE)
    assert s.drv.get_parameter('amplitude').value == 1.0          # paper_stepping's
    res = s.drv.set_parameters([rclpy.parameter.Parameter('ramp_time', value=3.0)])
    assert res[0].successful, res[0].reason
    assert s.transition('driver_node', Transition.TRANSITION_CLEANUP)
    res = s.drv.set_parameters([
        rclpy.parameter.Parameter('model_config', value=str(slow)),
        rclpy.parameter.Parameter('period', value=15.0)])          # the user's own period
    assert all(r.successful for r in res), [r.reason for r in res]
    assert s.transition('driver_node', Transition.TRANSITION_CONFIGURE)
    assert s.drv.get_parameter('amplitude').value == 0.8          # the new model's
    assert s.drv.get_parameter('period').value == 15.0            # as the user set it
    assert s.drv.get_parameter('ramp_time').value == 3.0
    assert s.drv.settings.amplitude_v == 0.8 and s.drv.settings.model_config == str(slow)
    assert s.drv._drive.settings.period_s == 15.0


def test_clock_is_advertised_only_while_active(rclpy_context):
    # faster than the wall clock: /clock, but only while it is published (an inactive
    # sim's advertised /clock would leave use_sim_time nodes waiting on nothing)
    from rclpy.node import Node
    sim = SimNode(autostart=False, context=rclpy_context, namespace='/clock_test', cli_args=[
        '--ros-args', '-p', 'real_time_factor:=2.0', '-p', 'visualization_rate:=0.0'])
    probe = Node('clock_probe', context=rclpy_context)
    try:
        from rclpy.lifecycle import TransitionCallbackReturn
        assert sim.on_configure(None) == TransitionCallbackReturn.SUCCESS
        assert not any(i.node_namespace == '/clock_test'
                       for i in probe.get_publishers_info_by_topic('/clock'))
        assert sim._sim_clock.publisher is None
        sim.on_activate(None)
        assert sim._sim_clock.publisher is not None
        sim.on_deactivate(None)
        assert sim._sim_clock.publisher is None
    finally:
        probe.destroy_node()
        sim.destroy_node()


def test_a_new_configure_starts_the_drive_as_start_enabled_says(rclpy_context):
    # disabled by ~/enable, deactivated, cleaned up: the next configure starts afresh
    drv = DriverNode(autostart=False, context=rclpy_context, namespace='/enable_test')
    try:
        from rclpy.lifecycle import TransitionCallbackReturn
        assert drv.on_configure(None) == TransitionCallbackReturn.SUCCESS
        drv.on_activate(None)
        drv._drive.enabled = False                 # as ~/enable false does
        drv.on_deactivate(None)
        drv.on_cleanup(None)
        assert drv.on_configure(None) == TransitionCallbackReturn.SUCCESS
        drv.on_activate(None)
        assert drv._drive.enabled is True          # start_enabled: true
        # an inactive driver refuses a trajectory
        drv.on_deactivate(None)
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
        drv._on_trajectory(JointTrajectory(joint_names=['rotor_joint'], points=[
            JointTrajectoryPoint(positions=[1.0])]))
        assert drv._count.rejected.get('trajectory') == 1
        assert 'inactive' in drv._count.last_rejection
    finally:
        drv.destroy_node()


def test_cleanup_stops_the_live_view_and_a_new_configure_serves_again(rclpy_context):
    import socket

    from rclpy.lifecycle import TransitionCallbackReturn
    sim = SimNode(autostart=False, context=rclpy_context, namespace='/live_test', cli_args=[
        '--ros-args', '-p', 'live:=true', '-p', 'live_port:=0',
        '-p', 'visualization_rate:=0.0'])

    def listening(port):
        with socket.socket() as s:
            return s.connect_ex(('127.0.0.1', port)) == 0
    try:
        assert sim.on_configure(None) == TransitionCallbackReturn.SUCCESS
        port = sim._live.port
        assert listening(port)
        assert sim.on_cleanup(None) == TransitionCallbackReturn.SUCCESS
        assert sim._live is None and not listening(port)        # its port freed
        assert sim.on_configure(None) == TransitionCallbackReturn.SUCCESS
        assert listening(sim._live.port)
    finally:
        sim.destroy_node()
    assert sim._live is None
