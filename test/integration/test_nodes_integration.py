"""sim_node and driver_node as separate processes over real DDS (issue section 4).

Each test gets its own ROS_DOMAIN_ID (scripts/test.sh gives the run a base and a span;
conftest ``ros_env``) with localhost discovery; every test stops its processes before the
next starts. The nodes run from their installed console scripts when present
(``lib/ipmc_motor_ros/`` or pip's ``bin/``), else as ``python -m ipmc_motor_ros.nodes.<node>``.
The observer is an in-process node on the test's domain. Every wait has a deadline.
"""

import ast
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

rclpy = pytest.importorskip('rclpy')
from bridges import TopicBasedBridge  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

from ipmc_motor_ros.ros import conversions as conv  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / 'config'
DEG = math.pi / 180.0


def installed_executable(name: str) -> Path | None:
    """Return the node's console script: colcon's ``lib/ipmc_motor_ros/`` or pip's ``bin/``."""
    prefix = Path(sys.prefix)
    for exe in (prefix / 'lib' / 'ipmc_motor_ros' / name, prefix / 'bin' / name):
        if exe.is_file() and os.access(exe, os.X_OK):
            return exe
    return None


def node_command(name: str) -> list[str]:
    exe = installed_executable(name)
    return [str(exe)] if exe else [sys.executable, '-m', f'ipmc_motor_ros.nodes.{name}']


def test_nodes_start_from_installed_console_scripts():
    # the venv of scripts/setup_venv.sh (README test command, CI) has the package installed:
    # there the processes below are the real console scripts, not ``python -m``
    if not (Path(sys.prefix) / '.ipmc_requirements').is_file():
        pytest.skip('not running in the scripts/setup_venv.sh venv (package not installed)')
    for name in ('sim_node', 'driver_node', 'recorder_node', 'replay_node',
                 'sim_lifecycle_node', 'driver_lifecycle_node'):
        exe = installed_executable(name)
        assert exe is not None, f'{name}: no console script in {sys.prefix}'
        assert 'ipmc_motor_ros' in exe.read_text(), exe


@pytest.fixture
def nodes(ros_env, tmp_path):
    """Start node processes on this test's domain; stop them (SIGINT, then SIGKILL)."""
    procs: list[subprocess.Popen] = []
    env = dict(ros_env)
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(ROOT), env.get('PYTHONPATH')) if p)

    def start(name: str, *ros_args: str) -> subprocess.Popen:
        log = open(tmp_path / f'{name}.log', 'w')
        p = subprocess.Popen([*node_command(name), '--ros-args', *ros_args],
                             stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path, env=env)
        p.log_path = tmp_path / f'{name}.log'
        procs.append(p)
        return p

    yield start
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=5)


class Observer:
    """An in-process node recording what the motor nodes publish."""

    def __init__(self, ctx, use_sim_time=False):
        over = [Parameter('use_sim_time', value=True)] if use_sim_time else []
        self.node = Node('observer', context=ctx, parameter_overrides=over)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.js: list[tuple[float, float]] = []         # (stamp, angle)
        self.js_now: list[tuple[float, float]] = []     # (stamp, observer clock)
        self.volts: list[tuple[float, np.ndarray]] = []  # (wall, applied)
        # (stamp of the last joint state before it, applied): the sim publishes both in one
        # tick with one stamp, so this dates a voltage by the sim's clock, not by when a
        # busy observer got round to it
        self.volts_stamped: list[tuple[float, np.ndarray]] = []
        self.arrays: dict[str, list] = {'actuator_currents': [], 'actuator_curvatures': []}
        self.clock: list[float] = []
        self.diag: dict[str, tuple] = {}
        self.diag_log: list[tuple[str, dict]] = []      # (node, values) of every status
        q = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        n = self.node
        n.create_subscription(JointState, 'joint_states', self._on_js, q)
        n.create_subscription(Float64MultiArray, 'actuator_voltages', self._on_volts, q)
        for topic, store in self.arrays.items():
            n.create_subscription(Float64MultiArray, topic,
                                  lambda m, s=store: s.append(np.asarray(m.data)), q)
        n.create_subscription(Clock, '/clock',
                              lambda m: self.clock.append(conv.time_to_s(m.clock)), q)
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, q)

    def _on_js(self, m):
        stamp = conv.time_to_s(m.header.stamp)
        self.js.append((stamp, float(m.position[0])))
        self.js_now.append((stamp, self.node.get_clock().now().nanoseconds * 1e-9))

    def _on_volts(self, m):
        applied = np.asarray(m.data)
        self.volts.append((time.monotonic(), applied))
        if self.js:
            self.volts_stamped.append((self.js[-1][0], applied))

    def _on_diag(self, m):
        for st in m.status:
            # keyed by the node's fully qualified name, as the status is named
            values = {kv.key: kv.value for kv in st.values}
            self.diag[st.name.split(':')[0]] = (conv.level_of(st), st.message, values)
            self.diag_log.append((st.name.split(':')[0], {**values,
                                                          'received_wall_s': time.monotonic()}))

    def until(self, pred, timeout, what, procs=()):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.ex.spin_once(timeout_sec=0.02)
            if pred():
                return
            for p in procs:
                if p.poll() is not None:
                    raise AssertionError(f'{p.args} exited with {p.returncode}:\n'
                                         + p.log_path.read_text()[-3000:])
        logs = ''.join(f'\n--- {p.args[-1]}\n' + p.log_path.read_text()[-2000:]
                       for p in procs)
        raise AssertionError(f'timed out after {timeout} s waiting for {what}{logs}')

    def sim_time(self):
        return self.js[-1][0] if self.js else -1.0

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()


@pytest.fixture
def observer(rclpy_context):
    obs = {}

    def make(use_sim_time=False):
        obs['o'] = Observer(rclpy_context, use_sim_time)
        return obs['o']
    yield make
    if 'o' in obs:
        obs['o'].close()


def plateaus(js, hold_s=1.0, band=0.5 * DEG):
    """Return the mean angle of each rest: >= hold_s simulated seconds within +-band."""
    out, seg = [], []
    for t, a in js:
        if seg and abs(a - seg[0][1]) > band:
            if seg[-1][0] - seg[0][0] >= hold_s:
                out.append(float(np.mean([x for _, x in seg])))
            seg = []
        seg.append((t, a))
    if seg and seg[-1][0] - seg[0][0] >= hold_s:
        out.append(float(np.mean([x for _, x in seg])))
    return out


def test_open_loop_turns_in_90_degree_steps(nodes, observer):
    obs = observer()
    # command_timeout 2 s: a CPU-starved driver on a shared machine must not trip it here
    sim = nodes('sim_node', '-p', 'real_time_factor:=5.0', '-p', 'visualization_rate:=0.0',
                '-p', 'command_timeout:=2.0')
    drv = nodes('driver_node', '-p', 'use_sim_time:=true')
    obs.until(lambda: obs.sim_time() > 0, 30.0, 'the sim', [sim, drv])
    obs.until(lambda: any(np.any(v) for _, v in obs.volts[-5:]), 20.0, 'the drive',
              [sim, drv])
    t_start = obs.sim_time()
    obs.until(lambda: obs.sim_time() > t_start + 20.5, 30.0, '20 s of simulated time',
              [sim, drv])
    rests = plateaus(obs.js)
    steps = np.diff(rests) / DEG
    trace = [round(a / DEG, 1) for _, a in obs.js[::100]]
    trips = obs.diag.get('/sim_node', (0, '', {}))[2].get('watchdog_trips')
    trace = f'{trace}; sim watchdog trips: {trips}'
    # every rest is a whole number of 90 deg stages from the last (a rest shorter than
    # hold_s under a loaded host merges two stages into one step of 180 deg)
    stages = np.round(steps / 90.0)
    assert len(steps) >= 1 and stages.sum() >= 2, \
        f'rests {np.round(np.array(rests) / DEG, 1)}; angles {trace}'
    assert np.all(stages >= 1) and np.all(np.abs(steps - 90.0 * stages) <= 5.0), \
        f'steps {steps} deg; angles {trace}'
    cur = np.array(obs.arrays['actuator_currents'])
    curv = np.array(obs.arrays['actuator_curvatures'])
    assert cur.shape[1] == 4 and curv.shape[1] == 4
    assert np.all(np.isfinite(cur)) and np.all(np.isfinite(curv))
    assert 1e-4 < np.abs(cur).max() < 0.1            # tens of mA at 1 V (paper Fig 11)
    assert 1.0 < np.abs(curv).max() < 50.0           # 1/m, mm tip deflections on 20 mm


def test_closed_loop_reaches_and_holds_a_position(nodes, observer):
    obs = observer()
    sim = nodes('sim_node', '-p', 'real_time_factor:=5.0', '-p', 'visualization_rate:=0.0')
    drv = nodes('driver_node', '-p', 'use_sim_time:=true', '-p', 'mode:=closed_loop',
                '-p', 'command:=position')
    pub = obs.node.create_publisher(Float64, 'position_command', 10)
    obs.until(lambda: obs.sim_time() > 0 and pub.get_subscription_count() > 0, 30.0,
              'the sim and the driver', [sim, drv])

    def commanded():
        pub.publish(Float64(data=math.pi))
        d = obs.diag.get('/driver_node')
        return d is not None and d[2]['position_command_rad'].startswith('3.14')
    obs.until(commanded, 10.0, 'the driver to take the command', [sim, drv])
    target, tol = math.pi, 6 * DEG
    obs.until(lambda: abs(obs.js[-1][1] - target) < tol, 60.0, 'the target', [sim, drv])
    t_reached = obs.sim_time()
    obs.until(lambda: obs.sim_time() > t_reached + 4.0, 20.0, '4 s of holding', [sim, drv])
    held = [a for t, a in obs.js if t >= t_reached]
    assert max(abs(a - target) for a in held) < tol


def test_a_ros2_control_bridge_and_a_trajectory_drive_the_motor(nodes, observer):
    """A ros2_control bridge's JointState commands, then a JointTrajectory, over DDS.

    As topic_based_ros2_control does (commands every cycle, joint_states read back), then
    as a joint_trajectory_controller client does.
    """
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    obs = observer()
    sim = nodes('sim_node', '-p', 'real_time_factor:=5.0', '-p', 'visualization_rate:=0.0')
    drv = nodes('driver_node', '-p', 'use_sim_time:=true', '-p', 'mode:=closed_loop',
                '-p', 'command:=position')
    traj_pub = obs.node.create_publisher(JointTrajectory, 'joint_trajectory', 10)
    errors = []
    obs.node.create_subscription(Float64, '/driver_node/tracking_error',
                                 lambda m: errors.append(m.data), 100)
    bridge = TopicBasedBridge(obs.node, 'rotor_joint', 'joint_commands', 'joint_states',
                              threshold=-1.0)      # the shipped block's (initial_value 0)
    obs.until(lambda: obs.sim_time() > 0 and bridge.pub.get_subscription_count() > 0
              and traj_pub.get_subscription_count() > 0 and bridge.latest is not None,
              30.0, 'the sim and the driver', [sim, drv])
    bridge.read()
    start = bridge.state['position']
    assert start == pytest.approx(obs.js[-1][1], abs=0.05)    # best effort reads the sim
    target, tol = start + math.pi / 2, 6 * DEG

    def bridge_cycle():          # the bridge writes the controller's command every cycle
        bridge.command['position'] = target
        bridge.cycle()
        return abs(bridge.state['position'] - target) < tol
    obs.until(bridge_cycle, 60.0, 'the bridge\'s position', [sim, drv])
    t_reached = obs.sim_time()
    obs.until(lambda: bridge.cycle() is not None and obs.sim_time() > t_reached + 3.0, 20.0,
              '3 s of holding', [sim, drv])
    assert abs(obs.js[-1][1] - target) < tol and abs(bridge.state['position'] - target) < tol
    # the bridge goes on repeating its command every cycle (no controller writes a new
    # one): that is no new command, so a trajectory sent meanwhile is followed.
    # A trajectory as joint_trajectory_controller's clients send one: a point at 0 s where
    # joint_states says the rotor is, then two more stages in 20 s, resting at each
    here = obs.js[-1][1]
    goal = here + math.pi
    msg = JointTrajectory(joint_names=['rotor_joint'], points=[
        JointTrajectoryPoint(positions=[here], velocities=[0.0],
                             time_from_start=Duration(sec=0)),
        JointTrajectoryPoint(positions=[here + math.pi / 2], velocities=[0.0],
                             time_from_start=Duration(sec=10)),
        JointTrajectoryPoint(positions=[goal], velocities=[0.0],
                             time_from_start=Duration(sec=20))])
    traj_pub.publish(msg)
    obs.until(lambda: bridge.cycle() is not None and errors, 10.0, 'tracking_error',
              [sim, drv])
    t0 = obs.sim_time()
    obs.until(lambda: bridge.cycle() is not None and obs.sim_time() > t0 + 24.0, 40.0,
              'the trajectory\'s end', [sim, drv])
    assert abs(obs.js[-1][1] - goal) < tol
    assert max(abs(e) for e in errors) < 30 * DEG
    obs.until(lambda: obs.diag.get('/driver_node', (0, '', {}))[2].get('trajectory') ==
              'none', 10.0, 'the trajectory done in diagnostics', [sim, drv])
    values = obs.diag['/driver_node'][2]
    assert 0.0 < float(values['tracking_error_rms_rad']) < 20 * DEG
    # a trajectory backwards is refused, the drive keeps holding
    traj_pub.publish(JointTrajectory(joint_names=['rotor_joint'], points=[
        JointTrajectoryPoint(positions=[here], time_from_start=Duration(sec=5))]))
    obs.until(lambda: obs.diag['/driver_node'][2].get('rejected_trajectory') == '1', 10.0,
              'the refusal counted', [sim, drv])
    assert 'behind' in obs.diag['/driver_node'][2]['last_rejection']
    assert drv.poll() is None and abs(obs.js[-1][1] - goal) < tol


def test_two_prefixed_motors_behind_their_bridges(nodes, observer):
    """Two motors of one robot description (urdf --prefix m1_ / m2_), each in its namespace.

    Each sim and driver take the joint_prefix; each bridge (one <ros2_control> block per
    motor) reads its motor's prefixed joint and drives it to its own target.
    """
    obs = observer()
    procs, bridges = [], {}
    for ns in ('m1', 'm2'):
        procs.append(nodes('sim_node', '-r', f'__ns:=/{ns}', '-p', f'joint_prefix:={ns}_',
                           '-p', 'real_time_factor:=5.0', '-p', 'visualization_rate:=0.0'))
        procs.append(nodes('driver_node', '-r', f'__ns:=/{ns}', '-p', f'joint_prefix:={ns}_',
                           '-p', 'use_sim_time:=true', '-p', 'mode:=closed_loop',
                           '-p', 'command:=position'))
        bridges[ns] = TopicBasedBridge(obs.node, f'{ns}_rotor_joint', f'/{ns}/joint_commands',
                                       f'/{ns}/joint_states', threshold=-1.0)
    obs.until(lambda: all(b.latest is not None and b.pub.get_subscription_count()
                          for b in bridges.values()), 40.0, 'both motors', procs)
    for b in bridges.values():
        b.read()
    targets = {'m1': bridges['m1'].state['position'] + math.pi / 2,
               'm2': bridges['m2'].state['position'] + math.pi}
    tol = 6 * DEG

    def cycle():
        for ns, b in bridges.items():
            b.command['position'] = targets[ns]
            b.cycle()
        return all(abs(b.state['position'] - targets[ns]) < tol for ns, b in bridges.items())
    obs.until(cycle, 90.0, 'each motor at its own target', procs)
    assert bridges['m1'].latest.name == ['m1_rotor_joint']
    assert bridges['m2'].latest.name == ['m2_rotor_joint']


def test_a_ros2_control_bridge_commands_the_speed(nodes, observer):
    """A velocity controller behind the bridge: the open-loop drive turns at that speed.

    The bridge sends position (still its initial value) and velocity every cycle (the
    shipped block's threshold -1: with the default 1e-5 it would judge on the position
    alone); the driver, ``command: velocity``, takes the velocity.
    """
    obs = observer()
    sim = nodes('sim_node', '-p', 'real_time_factor:=5.0', '-p', 'visualization_rate:=0.0',
                '-p', 'command_timeout:=2.0')
    drv = nodes('driver_node', '-p', 'use_sim_time:=true', '-p', 'command:=velocity',
                '-p', 'wait_for_encoder:=true')
    bridge = TopicBasedBridge(obs.node, 'rotor_joint', 'joint_commands', 'joint_states',
                              threshold=-1.0)
    speed = 0.2                                   # rad/s: Ts = pi / 0.2 = 15.7 s
    bridge.command['velocity'] = speed

    def cycle():
        bridge.cycle()
        got = obs.diag.get('/driver_node', (0, '', {}))[2].get('velocity_command_radps')
        return bool(obs.js) and got not in (None, 'none') and float(got) == pytest.approx(speed)
    obs.until(cycle, 40.0, 'the driver to take the bridge\'s speed', [sim, drv])
    # over two drive periods (the first may lose a stage to where the rotor starts against
    # the drive's phase: over one, 0.105 rad/s was measured once)
    t0, a0 = obs.js[-1]
    obs.until(lambda: bridge.cycle() is not None and obs.sim_time() > t0 + 2 * math.pi / speed,
              60.0, 'two drive periods', [sim, drv])
    t1, a1 = obs.js[-1]
    mean = (a1 - a0) / (t1 - t0)
    assert mean == pytest.approx(speed, rel=0.1), mean      # measured 0.2000 over 31.4 s
    assert bridge.published > 100 and drv.poll() is None


def test_watchdog_after_driver_sigkill(nodes, observer):
    obs = observer()
    sim = nodes('sim_node', '-p', 'command_timeout:=0.5', '-p', 'visualization_rate:=0.0')
    drv = nodes('driver_node', '-p', 'amplitude:=1.0')
    obs.until(lambda: obs.volts and np.abs(obs.volts[-1][1]).max() > 0.02, 30.0,
              'the drive to reach the sim', [sim, drv])
    drv.send_signal(signal.SIGKILL)
    drv.wait(timeout=5)
    t_kill = time.time()              # the sim stamps with ROS time = the system clock (rtf 1)
    obs.until(lambda: not np.any(obs.volts[-1][1]), 10.0, 'the watchdog', [sim])
    first_zero = next(t for t, v in obs.volts_stamped if t >= t_kill and not np.any(v))
    # dated by the sim's own stamps, not by when this observer read them: the sim keeps every
    # state message for a slower reader (1000 deep), so a busy test process sees them late
    # (3.3 s after the kill in one CI run), not never. Expected: command_timeout after the
    # last command (which came before the kill) plus a 10 ms tick; margin for a sim stalled
    # under load: its executor may take queued commands late, and each is dated when taken
    # (0.40-0.43 s with both cores held; 2.47 s once in a fresh-clone suite, 3.5 s once
    # beside another suite). (No lower bound: a CPU-starved driver may have sent its last
    # command well before the kill.)
    assert first_zero - t_kill < 0.5 + 3.0
    obs.diag.pop('/sim_node', None)
    obs.until(lambda: '/sim_node' in obs.diag, 3.0, 'diagnostics', [sim])
    level, message, values = obs.diag['/sim_node']
    assert level == conv.DIAG_WARN and values['watchdog'] == 'timed out'
    # the sim's own account: zeroed at the first tick past command_timeout after the last
    # command it received (10 ms ticks; margin for a stalled process under load)
    assert 0.5 < float(values['watchdog_trip_age_s']) < 0.5 + 1.5


def test_parameters_from_yaml_and_invalid_refused(nodes, observer, tmp_path):
    from rclpy.parameter_client import AsyncParameterClient
    user = tmp_path / 'user.yaml'
    user.write_text('sim_node:\n  ros__parameters:\n    publish_rate: 50.0\n'
                    '    real_time_factor: 4.0\n    command_timeout: 0.7\n')
    obs = observer()
    sim = nodes('sim_node', '--params-file', str(CONFIG / 'sim_node.yaml'),
                '--params-file', str(user))
    obs.until(lambda: len(obs.js) > 20 and '/sim_node' in obs.diag, 30.0, 'the sim', [sim])
    # publish_rate 50 Hz from the user file: stamps on the 20 ms grid of sim time (a gap of
    # two steps allowed: at 4x a loaded observer's queue may drop a message; 100 Hz fails)
    steps = np.diff([t for t, _ in obs.js[-20:]])
    assert np.allclose(steps / 0.02, np.round(steps / 0.02), atol=1e-4), steps
    assert steps.min() == pytest.approx(0.02, abs=1e-6) and steps.max() <= 0.04 + 1e-6, steps
    assert obs.clock                                 # real_time_factor 4: /clock published
    level, message, values = obs.diag['/sim_node']
    assert values['parameters_refused'] == '0'
    assert values['command_timeout_s'] == '0.7'      # the user file's, after the shipped
    assert values['real_time_factor_target'] == '4'
    client = AsyncParameterClient(obs.node, 'sim_node')
    assert client.wait_for_services(timeout_sec=10.0)
    fut = client.set_parameters([Parameter('publish_rate', value=30.0),
                                 Parameter('model_config', value='/no/such/motor.yaml')])
    obs.until(fut.done, 10.0, 'set_parameters', [sim])
    results = fut.result().results
    assert not results[0].successful and 'integer multiple' in results[0].reason
    assert not results[1].successful and 'not found' in results[1].reason
    fut = client.set_parameters([Parameter('load_torque', value=1e-6)])
    obs.until(fut.done, 10.0, 'set_parameters', [sim])
    assert fut.result().results[0].successful


def test_clock_consistent_with_use_sim_time(nodes, observer):
    obs = observer(use_sim_time=True)
    sim = nodes('sim_node', '-p', 'real_time_factor:=0.0')
    obs.until(lambda: len(obs.js_now) > 200 and len(obs.clock) > 200, 30.0,
              'state and /clock', [sim])
    clocks = np.array(obs.clock)
    assert np.all(np.diff(clocks) > 0)                                # monotonic
    ticks = np.diff(clocks) / 0.01                                    # one /clock per tick
    assert np.allclose(ticks, np.round(ticks), atol=1e-6)
    stamps = np.array([s for s, _ in obs.js_now])
    # every state stamp is a /clock tick value: on the same 10 ms grid, and the two topics
    # cover the same stretch of simulated time. Free running, the observer may miss
    # messages of either topic and its two subscriptions match the publisher at different
    # moments, so neither a one-to-one match nor equal first values can be required.
    assert np.allclose(stamps / 0.01, np.round(stamps / 0.01), atol=1e-6)
    overlap_s = min(stamps.max(), clocks.max()) - max(stamps.min(), clocks.min())
    assert overlap_s > 0.5, (stamps.min(), stamps.max(), clocks.min(), clocks.max())
    # the observer's ROS clock follows /clock: a state stamp is not ahead of it by more
    # than a few ticks (the clock's best-effort depth-1 subscription may deliver a tick's
    # /clock after that tick's state), and the observer's time is simulated time (near
    # the stamps, not the wall clock)
    for stamp, now in obs.js_now[50:]:
        assert stamp <= now + 0.05 + 1e-9
        assert now - stamp < 30.0
    assert obs.node.get_clock().now().nanoseconds * 1e-9 < 1e6
    # free running, the diagnostics come every second, each with the ticks of a second
    # (a zero-period tick timer once delayed the 1 Hz timer's expiries into bursts, the
    # later ones of a burst read over microseconds: a factor of 0 and seconds without one)
    mark = len(obs.diag_log)
    obs.until(lambda: sum(n == '/sim_node' for n, _ in obs.diag_log[mark:]) >= 5, 15.0,
              'five diagnostics', [sim])
    seen = [v for n, v in obs.diag_log[mark:] if n == '/sim_node']
    assert all(float(v['real_time_factor_achieved']) > 1.0 for v in seen), seen
    times = [float(v['sim_time_s']) for v in seen]
    assert np.all(np.diff(times) > 0.5), times
    wall = [float(v['received_wall_s']) for v in seen]
    assert np.all(np.diff(wall) < 1.6), wall


def test_launch_file_parses():
    path = ROOT / 'launch' / 'ipmc_motor.launch.py'
    tree = ast.parse(path.read_text())
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in names
    # every node it starts is one of the package's console scripts, every parameter file
    # it names is shipped (a renamed node or file would break ros2 launch)
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    executables = {kw.value.value for c in calls for kw in c.keywords
                   if kw.arg == 'executable' and isinstance(kw.value, ast.Constant)}
    scripts = set(re.findall(r"'(\w+) = ipmc_motor_ros\.", (ROOT / 'setup.py').read_text()))
    # (and robot_state_publisher, static_transform_publisher: other packages')
    assert executables - {'robot_state_publisher', 'static_transform_publisher'} == {
        'recorder_node'} <= scripts
    # sim_node and driver_node: plain or managed, from launch_args.executables
    from ipmc_motor_ros.ros.launch_args import executables as exes
    for managed in ('false', 'true'):
        assert set(exes(managed).values()) <= scripts
    files = {a.value.replace('<config>/', '') for a in ast.walk(tree)
             if isinstance(a, ast.Constant) and isinstance(a.value, str)
             and a.value.startswith('<config>/')}
    assert files == {'sim_node.yaml', 'driver_node.yaml'}
    assert all((ROOT / 'config' / f).is_file() for f in files), files


def test_launch_description_builds():
    path = ROOT / 'launch' / 'ipmc_motor.launch.py'
    import importlib
    try:   # (the repo's launch/ folder is a namespace package: look for the real one)
        ok = hasattr(importlib.import_module('launch'), 'LaunchDescription')
        importlib.import_module('launch_ros.actions')
    except ImportError:
        ok = False
    if not ok:
        pytest.skip('launch/launch_ros are not on PyPI (no ros-jazzy-launch wheel); '
                    'only the syntax and content were checked')
    import importlib.util
    spec = importlib.util.spec_from_file_location('ipmc_launch', path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.generate_launch_description().entities


@pytest.mark.parametrize('sig', [signal.SIGTERM, signal.SIGINT])
def test_driver_publishes_zero_volts_on_shutdown_signal(nodes, observer, sig):
    obs = observer()
    got: list[np.ndarray] = []
    obs.node.create_subscription(Float64MultiArray, 'phase_voltages',
                                 lambda m: got.append(np.asarray(m.data)),
                                 QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    drv = nodes('driver_node', '-p', 'amplitude:=1.0')
    obs.until(lambda: got and np.abs(got[-1]).max() > 0.02, 30.0, 'the drive', [drv])
    drv.send_signal(sig)
    deadline = time.monotonic() + 10.0
    while drv.poll() is None and time.monotonic() < deadline:
        obs.ex.spin_once(timeout_sec=0.02)
    assert drv.poll() == 0, drv.log_path.read_text()[-2000:]
    obs.until(lambda: not np.any(got[-1]), 5.0, 'the 0 V message')   # delivered after exit
    assert 'Traceback' not in drv.log_path.read_text()


def test_namespace_and_remap_move_every_relative_topic(nodes, observer):
    obs = observer()
    ns = '/motor_a'
    seen: dict[str, list] = {'js': [], 'root_js': [], 'volts': []}
    q = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    obs.node.create_subscription(JointState, f'{ns}/rotor_states', seen['js'].append, q)
    obs.node.create_subscription(JointState, '/joint_states', seen['root_js'].append, q)
    obs.node.create_subscription(Float64MultiArray, f'{ns}/actuator_voltages',
                                 lambda m: seen['volts'].append(np.asarray(m.data)), q)
    sim = nodes('sim_node', '-r', f'__ns:={ns}', '-r', 'joint_states:=rotor_states',
                '-p', 'visualization_rate:=0.0', '-p', 'command_timeout:=2.0')
    drv = nodes('driver_node', '-r', f'__ns:={ns}', '-p', 'amplitude:=1.0')
    # the namespaced driver's phase_voltages reach the namespaced sim, whose remapped state
    # appears under the namespace; nothing of it on the root names
    obs.until(lambda: seen['volts'] and np.abs(seen['volts'][-1]).max() > 0.02, 30.0,
              'the namespaced drive to reach the sim', [sim, drv])
    obs.until(lambda: len(seen['js']) > 10, 10.0, f'{ns}/rotor_states', [sim, drv])
    assert seen['root_js'] == [] and obs.js == []
    names = dict(obs.node.get_topic_names_and_types())
    for topic in (f'{ns}/phase_voltages', f'{ns}/actuator_currents', f'{ns}/encoder'):
        assert topic in names, sorted(names)
    for root in ('/phase_voltages', '/actuator_currents', '/joint_states', '/encoder'):
        assert obs.node.count_publishers(root) == 0, root   # (the observer subscribes there)
    assert f'{ns}/sim_node/pause' in dict(obs.node.get_service_names_and_types())


def test_two_namespaced_motors_keep_apart(nodes, observer, tmp_path):
    """Two motors at once, each under its namespace, with the same user params file.

    The file applies to both, their diagnostics do not overwrite each other, no /clock;
    both at real_time_factor 2 each reports the other's /clock.
    """
    obs = observer()
    user = tmp_path / 'sim.yaml'
    user.write_text('/**/sim_node:\n  ros__parameters:\n    publish_rate: 50.0\n'
                    '    visualization_rate: 0.0\n')
    rates = {}
    for ns in ('m1', 'm2'):
        got = rates.setdefault(ns, [])
        obs.node.create_subscription(JointState, f'/{ns}/joint_states', got.append, 100)
    procs = []
    for ns in ('m1', 'm2'):
        procs.append(nodes('sim_node', '-r', f'__ns:=/{ns}', '--params-file', str(user)))
        procs.append(nodes('driver_node', '-r', f'__ns:=/{ns}'))
    obs.until(lambda: all(len(v) > 30 for v in rates.values())
              and {'/m1/sim_node', '/m2/sim_node', '/m1/driver_node', '/m2/driver_node'}
              <= set(obs.diag), 40.0, 'both motors and their diagnostics', procs)
    for ns, msgs in rates.items():
        # (the median gap: a tick late on a loaded host is followed by catch-up ticks)
        stamps = [conv.time_to_s(m.header.stamp) for m in msgs[-20:]]
        assert np.median(np.diff(stamps)) == pytest.approx(0.02, rel=0.25), ns
        assert obs.diag[f'/{ns}/sim_node'][2]['publish_rate_hz'] != ''
    assert obs.node.count_publishers('/clock') == 0      # wall clock: none advertised
    # both faster than the wall clock: two /clock sources, each names the other
    from rclpy.parameter_client import AsyncParameterClient
    for ns in ('m1', 'm2'):
        client = AsyncParameterClient(obs.node, f'/{ns}/sim_node')
        assert client.wait_for_services(timeout_sec=10.0)
        got = client.get_parameters(['publish_rate'])    # 50 Hz: the file applies to both
        obs.until(got.done, 10.0, 'get_parameters', procs)
        assert got.result().values[0].double_value == 50.0, ns
        fut = client.set_parameters([Parameter('real_time_factor', value=2.0)])
        obs.until(fut.done, 10.0, 'set_parameters', procs)
        assert fut.result().results[0].successful, fut.result().results[0].reason

    def both_warn():
        return all(obs.diag[f'/{ns}/sim_node'][2]['other_clock_publishers'] == f'/{other}/sim_node'
                   and obs.diag[f'/{ns}/sim_node'][0] >= conv.DIAG_WARN
                   for ns, other in (('m1', 'm2'), ('m2', 'm1')))
    obs.until(both_warn, 20.0, 'each sim naming the other /clock', procs)
    assert 'two time bases' in obs.diag['/m1/sim_node'][1]


def test_two_namespaced_motors_each_held_for_its_own_recorder(nodes, observer, tmp_path):
    """Two held motors: a driver and a viewer together on every topic do not start one.

    As under the launch file: the driver reads encoder (and /clock), a viewer joint_states
    and the rest; only one node subscribing to all of them (its recorder) starts a motor,
    and each bag then holds its run from the first tick.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    obs = observer()
    procs, seen = [], {}
    for ns in ('m1', 'm2'):
        procs.append(nodes('sim_node', '-r', f'__ns:=/{ns}', '-p', 'visualization_rate:=0.0',
                           '-p', 'wait_for_subscribers:=60.0'))
        procs.append(nodes('driver_node', '-r', f'__ns:=/{ns}', '-p', 'wait_for_encoder:=true'))
        seen[ns] = []
        for topic in ('joint_states', 'actuator_states', 'actuator_currents',
                      'actuator_curvatures', 'actuator_voltages'):       # a viewer: all
            typ = JointState if topic.endswith('states') else Float64MultiArray
            obs.node.create_subscription(typ, f'/{ns}/{topic}', seen[ns].append, 10)
    # every topic has a subscriber (viewer + driver), for a while: still held
    obs.until(lambda: all(obs.node.count_subscribers(f'/{ns}/encoder') > 0
                          and obs.node.count_publishers(f'/{ns}/joint_states') > 0
                          for ns in ('m1', 'm2')), 40.0, 'both motors and drivers', procs)
    quiet = time.monotonic() + 1.0
    obs.until(lambda: time.monotonic() > quiet, 5.0, 'a held second', procs)
    assert seen == {'m1': [], 'm2': []}
    bags = {ns: tmp_path / f'bag_{ns}' for ns in ('m1', 'm2')}
    recs = [nodes('recorder_node', '-r', f'__ns:=/{ns}', '-p', f'output:={bags[ns]}',
                  '-p', 'discovery_period:=0.05') for ns in ('m1', 'm2')]
    obs.until(lambda: all(len(v) > 250 for v in seen.values()), 60.0, 'both running',
              procs + recs)
    for rec in recs:
        rec.send_signal(signal.SIGINT)
        assert rec.wait(timeout=30) == 0, rec.log_path.read_text()[-2000:]
    for ns, bag in bags.items():
        with next(bag.glob('*.mcap')).open('rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            first = {}
            for _, channel, _, m in reader.iter_decoded_messages(
                    topics=[f'/{ns}/joint_states', f'/{ns}/actuator_voltages']):
                first.setdefault(channel.topic, m)
        # the first tick's state: at rest where it starts (the joint is the rotation since
        # t = 0), before the driver's first command (it waits for the first encoder
        # reading): a bag missing the start would begin with the waveform running
        js, volts = first[f'/{ns}/joint_states'], first[f'/{ns}/actuator_voltages']
        assert js.position[0] == 0.0 and js.velocity[0] == 0.0, (ns, js)
        assert list(volts.data) == [0.0] * 4, (ns, volts.data)


def test_a_recorded_run_starts_at_t0_and_logs_sim_time(nodes, observer, tmp_path):
    """A held sim and a recorder under use_sim_time: the bag starts at t = 0, on sim time.

    sim_node waits (wait_for_subscribers) until recorder_node subscribed to every topic.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    obs = observer()
    bag = tmp_path / 'bag'
    sim = nodes('sim_node', '-p', 'real_time_factor:=5.0', '-p', 'visualization_rate:=0.0',
                '-p', 'wait_for_subscribers:=30.0')
    # the recorder starts late: the sim must not have run meanwhile
    obs.until(lambda: obs.node.count_publishers('joint_states') > 0, 30.0, 'the sim', [sim])
    assert obs.js == []            # held: the observer does not subscribe to every topic
    obs.until(lambda: obs.clock, 10.0, '/clock while held', [sim])
    assert set(obs.clock) == {0.0}  # the time is there, standing at 0
    rec = nodes('recorder_node', '-p', f'output:={bag}', '-p', 'use_sim_time:=true',
                '-p', 'discovery_period:=0.05')
    obs.until(lambda: obs.sim_time() > 3.0, 60.0, '3 s of simulated time', [sim, rec])
    rec.send_signal(signal.SIGINT)
    assert rec.wait(timeout=30) == 0, rec.log_path.read_text()[-2000:]
    first_stamp, first_log = None, None
    with next(bag.glob('*.mcap')).open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, message, m in reader.iter_decoded_messages(topics=['/joint_states']):
            first_stamp = conv.time_to_s(m.header.stamp)
            first_log = message.log_time * 1e-9
            break
    assert first_stamp is not None and first_stamp <= 0.05, first_stamp   # from t = 0
    assert first_log <= 0.1, first_log                   # sim time, not the wall clock
