"""driver_node in-process on a per-test Context: drive output, enable, bad input, params."""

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
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

from ipmc_motor_ros.nodes import driver_node  # noqa: E402
from ipmc_motor_ros.ros import conversions as conv  # noqa: E402


class Harness(NodeHarness):
    """The driver node plus a probe node on one executor; waits with deadlines."""

    def __init__(self, ctx, *args):
        self.drv = driver_node.DriverNode(context=ctx, cli_args=['--ros-args', *args])
        super().__init__(ctx, self.drv)
        self.out: list = []
        self.diags: list = []
        self.probe.create_subscription(Float64MultiArray, 'phase_voltages', self.out.append, 50)
        self.probe.create_subscription(DiagnosticArray, '/diagnostics', self.diags.append, 10)
        self.vel = self.probe.create_publisher(Float64, 'velocity_command', 10)
        self.pos = self.probe.create_publisher(Float64, 'position_command', 10)

    def more(self, n=5):
        k = len(self.out)
        self.until(lambda: len(self.out) >= k + n, 5.0, f'{n} phase_voltages')
        return [np.asarray(m.data) for m in self.out[k:]]

    def diag(self):
        return self.next_diag(self.diags)


def drv_args(*args):
    return pytest.mark.parametrize('harness', [args], indirect=True)


@pytest.fixture
def harness(rclpy_context, request):
    """Yield the harness; ``drv_args`` gives the driver's --ros-args."""
    h = Harness(rclpy_context, *getattr(request, 'param', ()))
    yield h
    h.close()


def test_help_exits_zero_without_ros():
    out = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.nodes.driver_node', '-h'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    for word in ('mode', 'open_loop', 'control_rate', 'velocity_command', '~/enable'):
        assert word in out.stdout


def test_default_is_the_papers_open_loop_drive(harness):
    h = harness
    msgs = h.more(30)                                    # (within 5 s: the timer runs)
    u = msgs[-1]
    assert u.shape == (4,) and h.out[-1].layout.dim[0].label == 'actuator'
    # eq (7) with phases (0, pi, pi, 0): u1 = u4 = -u2 = -u3 = U sin(2 pi t / 12.5)
    assert np.allclose(u[0], u[3]) and np.allclose(u[1], u[2]) and np.allclose(u[0], -u[1])
    drive = h.drv.drive
    t = drive.open_loop_angle() / drive.config.stage_angle_rad * 0.5 * 12.5
    assert u[0] == pytest.approx(math.sin(2 * math.pi * t / 12.5), abs=0.02)
    assert 0.0 < u[0] <= 1.0                              # first half period, U = 1 V


def test_enable_service_and_zero_on_shutdown(harness):
    h = harness
    cli = h.probe.create_client(SetBool, 'driver_node/enable')
    assert cli.wait_for_service(timeout_sec=5.0)
    h.more(3)
    fut = cli.call_async(SetBool.Request(data=False))
    h.until(fut.done, 5.0, 'enable response')
    assert fut.result().success
    assert all(not np.any(u) for u in h.more(5)[1:])
    level, message, values = h.diag()
    assert values['enabled'] == 'false' and 'disabled' in message
    fut = cli.call_async(SetBool.Request(data=True))
    h.until(fut.done, 5.0, 'enable response')
    h.until(lambda: np.any(np.asarray(h.out[-1].data)), 5.0, 'the drive to resume')
    h.drv.on_exit()
    h.until(lambda: not np.any(np.asarray(h.out[-1].data)), 5.0, '0 V on shutdown')


def test_bad_commands_rejected_and_counted(harness):
    h = harness
    h.until(lambda: h.vel.get_subscription_count() > 0, 5.0, 'subscription')
    for v in (math.nan, math.inf, 99.0):
        h.vel.publish(Float64(data=v))
    h.pos.publish(Float64(data=-math.inf))
    h.until(lambda: h.drv.commands_rejected == 4, 5.0, 'the rejections')
    assert h.drv.drive.speed_command is None and h.drv.drive.position_command is None
    level, message, values = h.diag()
    assert values['commands_rejected'] == '4'
    assert values['rejected_nonfinite'] == '3' and values['rejected_range'] == '1'
    assert values['last_rejection'].split()[0] in ('velocity_command', 'position_command')
    assert len(h.more(5)) >= 5                            # still publishing


def test_velocity_command_zero_stops_open_loop(harness):
    h = harness
    h.until(lambda: h.vel.get_subscription_count() > 0, 5.0, 'subscription')
    h.more(3)
    h.vel.publish(Float64(data=0.0))
    h.until(lambda: h.drv.drive.speed_command == 0.0, 5.0, 'the command')
    h.more(2)
    frozen = h.more(10)
    assert all(np.allclose(u, frozen[0]) for u in frozen)  # phase stopped
    h.vel.publish(Float64(data=0.2))                        # pi / 0.2 = 15.7 s period
    h.until(lambda: h.drv.drive.speed_command == 0.2, 5.0, 'the command')
    moving = h.more(10)                                      # (the rates: test/model)
    assert not all(np.allclose(u, moving[0]) for u in moving)


def test_parameter_changes_validated(harness):
    h = harness
    d = h.drv

    def refused(name, value):
        res = d.set_parameters([Parameter(name, value=value)])[0]
        assert not res.successful, (name, value)
        return res.reason

    assert "'fast' is not one of" in refused('mode', 'fast')
    assert 'range' in refused('period', 0.0)
    assert 'max_voltage' in refused('amplitude', 3.0)
    assert 'not found' in refused('model_config', '/no/such/motor.yaml')
    assert 'expected 4' in refused('phase_offsets', [0.0, 1.0])
    ok = d.set_parameters([Parameter('amplitude', value=2.0)])[0]
    assert ok.successful
    h.until(lambda: np.max(np.abs(h.out[-1].data)) > 1.0 if h.out else False, 5.0,
            'the new amplitude')
    level, message, values = h.diag()
    assert int(values['parameters_refused']) == 5   # rclpy's range refusal (period) too
    assert values['last_parameter_refusal'].startswith('phase_offsets')


@drv_args('-p', 'mode:=closed_loop', '-p', 'command:=position', '-p',
          'encoder_timeout:=0.3')
def test_closed_loop_waits_for_encoder_then_times_out(harness):
    from sensor_msgs.msg import JointState
    h = harness
    assert all(not np.any(u) for u in h.more(5))          # no encoder: 0 V
    level, message, values = h.diag()
    assert level == conv.DIAG_WARN and values['state'] == 'waiting for encoder'
    enc = h.probe.create_publisher(JointState, 'encoder', 10)
    h.until(lambda: enc.get_subscription_count() > 0, 5.0, 'subscription')
    h.pos.publish(Float64(data=math.pi))
    h.until(lambda: h.drv.drive.position_command == math.pi, 5.0, 'the command')
    # readings until the loop drives (one alone may time out before a starved host's next
    # control tick), then none
    reading = conv.encoder_joint_state(0.0, 0.0, conv.time_msg(0))
    h.until(lambda: enc.publish(reading) or np.any(np.asarray(h.out[-1].data)), 5.0,
            'the closed loop to drive')
    h.until(lambda: h.drv.drive.state == 'encoder timed out', 3.0, 'the encoder timeout')
    h.until(lambda: not np.any(np.asarray(h.out[-1].data)), 3.0, '0 V')


@drv_args('-p', 'mode:=closed_loop', '-p', 'command:=position')
def test_bad_encoder_readings_rejected_and_counted(harness):
    from sensor_msgs.msg import JointState
    h = harness
    enc = h.probe.create_publisher(JointState, 'encoder', 10)
    h.until(lambda: enc.get_subscription_count() > 0, 5.0, 'subscription')
    good = conv.encoder_joint_state(0.25, 0.0, conv.time_msg(0))
    enc.publish(good)
    h.until(lambda: h.drv.drive.encoder is not None, 5.0, 'the good reading')
    bad = [JointState(name=['rotor_joint'], position=[math.nan], velocity=[0.0]),  # NaN
           JointState(name=['rotor_joint'], position=[0.0], velocity=[math.inf]),  # inf
           JointState(name=['rotor_joint'], position=[]),                    # no position
           JointState(name=['other_joint'], position=[1.0])]                 # wrong joint
    for m in bad:
        enc.publish(m)
    h.until(lambda: h.drv.commands_rejected == 4, 5.0, 'the rejections')
    assert h.drv.drive.encoder == (0.25, 0.0)                # the last good reading kept
    level, message, values = h.diag()
    assert values['commands_rejected'] == '4' and values['rejected_nonfinite'] == '2'
    assert values['last_rejection'].startswith('encoder')
    assert len(h.more(5)) >= 5                               # still publishing


def test_gain_changes_validated(harness):
    d = harness.drv
    for name, value in (('kp', -0.1), ('ki', math.nan), ('kd', 1e9)):
        res = d.set_parameters([Parameter(name, value=value)])[0]
        assert not res.successful, (name, value)
    assert (d.get_parameter('kp').value, d.get_parameter('kd').value) == (1.5, 4.0)
    assert d.set_parameters([Parameter('kp', value=2.0)])[0].successful
    assert d.drive.settings.gains.kp_v_per_rad == 2.0         # the drive has it


@drv_args('-p', 'period:=10.0')
def test_period_below_min_period_is_allowed(harness):
    # min_period limits commands only: a user's faster default period is taken as given
    assert harness.drv.get_parameter('period').value == 10.0
    assert harness.drv.drive.settings.period_s == 10.0
    level, message, values = harness.diag()
    assert values['parameters_refused'] == '0'


def test_the_drive_defaults_come_from_the_model_config(rclpy_context, tmp_path):
    # a motor YAML with another drive: the node declares that drive and plays it
    from motor_yaml import motor_yaml

    def edit(data):
        data['drive'].update(amplitude_v=0.8, period_s=10.0, max_voltage_v=2.0)
        data['drive']['closed_loop']['kp_v_per_rad'] = 2.5

    path = motor_yaml(tmp_path / 'motor.yaml', edit)
    h = Harness(rclpy_context, '-p', f'model_config:={path}', '-p', 'period:=8.0')
    try:
        got = {n: h.drv.get_parameter(n).value
               for n in ('amplitude', 'period', 'max_voltage', 'kp')}
        assert got == {'amplitude': 0.8, 'period': 8.0, 'max_voltage': 2.0, 'kp': 2.5}
        peak = max(float(np.max(np.abs(u))) for u in h.more(60))
        assert 0.0 < peak <= 0.8 + 1e-12
    finally:
        h.close()


@drv_args('-p', 'wait_for_encoder:=true', '-p', 'ramp_time:=0.0')
def test_wait_for_encoder_starts_the_waveform_with_the_motor(harness):
    # nothing until the first encoder reading; then the open-loop waveform from its t = 0
    from sensor_msgs.msg import JointState
    h = harness
    h.until(lambda: h.diags, 5.0, 'diagnostics')
    level, message, values = h.diag()
    assert level == conv.DIAG_WARN and values['state'] == 'waiting for encoder'
    assert h.out == []
    enc = h.probe.create_publisher(JointState, 'encoder', 10)
    h.until(lambda: enc.get_subscription_count() > 0, 5.0, 'subscription')
    enc.publish(conv.encoder_joint_state(0.0, 0.0, conv.time_msg(0)))
    first = h.more(1)[0]
    # eq (7) U sin(2 pi t / Ts + phi_k) at the drive's time: its first tick, not the >= 1 s
    # since the node started (that would be |u| >= sin(2 pi / 12.5) = 0.48 V)
    period = h.drv.get_parameter('period').value
    t_first = math.asin(min(1.0, np.abs(first).max())) * period / (2 * math.pi)
    assert t_first < 0.2, (first, t_first)
    h.until(lambda: h.diag()[2]['state'] == 'running', 5.0, 'the state running')


@drv_args('-p', 'mode:=closed_loop', '-p', 'command:=position')
def test_a_trajectory_starts_at_its_stamp_and_repeated_bridge_commands_keep_it(harness):
    from builtin_interfaces.msg import Duration
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    h = harness
    enc = h.probe.create_publisher(JointState, 'encoder', 10)
    traj = h.probe.create_publisher(JointTrajectory, 'joint_trajectory', 10)
    bridge = h.probe.create_publisher(JointState, 'joint_commands', 10)
    h.until(lambda: enc.get_subscription_count() and traj.get_subscription_count()
            and bridge.get_subscription_count(), 5.0, 'subscriptions')
    enc.publish(conv.encoder_joint_state(0.0, 0.0, conv.time_msg(0)))
    h.until(lambda: h.drv.drive.encoder is not None, 5.0, 'the encoder reading')
    # a bridge's command, repeated (as every control cycle)
    for _ in range(3):
        bridge.publish(JointState(name=['rotor_joint'], position=[0.2]))
    h.until(lambda: h.drv.drive.position_command == 0.2, 5.0, 'the bridge command')
    now = h.drv.get_clock().now().nanoseconds * 1e-9
    msg = JointTrajectory(joint_names=['rotor_joint'], points=[
        JointTrajectoryPoint(positions=[0.0], time_from_start=Duration(sec=0)),
        JointTrajectoryPoint(positions=[1.0], time_from_start=Duration(sec=4))])
    msg.header.stamp = conv.time_msg(now + 2.0)            # start in 2 s
    traj.publish(msg)
    h.until(lambda: h.drv.drive.trajectory is not None, 5.0, 'the trajectory')
    # it starts at its stamp: 2 s after `now` on the driver's clock (drive time + its origin)
    # (50 ms: two clock reads apart in a loaded process; a start on arrival is 2 s off)
    assert h.drv.drive._traj_t0 + h.drv._t0 == pytest.approx(now + 2.0, abs=0.05)
    assert h.drv.drive.trajectory.sample(-1.0) == (0.0, 0.0)  # held at the start till then
    for _ in range(3):                                          # the bridge repeats itself
        bridge.publish(JointState(name=['rotor_joint'], position=[0.2]))
    h.more(10)
    assert h.drv.drive.trajectory is not None                   # still following
    bridge.publish(JointState(name=['rotor_joint'], position=[0.3]))   # a new command
    h.until(lambda: h.drv.drive.trajectory is None, 5.0, 'the new command to end it')
    assert h.drv.drive.position_command == 0.3
    # a stamp on another clock (the wall clock to a use_sim_time driver): refused
    msg.header.stamp = conv.time_msg(now + 1.0e6)
    traj.publish(msg)
    h.until(lambda: h.drv._count.rejected.get('trajectory'), 5.0, 'the refusal')
    assert 'ahead of this node' in h.drv._count.last_rejection and h.drv.drive.trajectory is None


@drv_args('-p', 'mode:=closed_loop', '-p', 'command:=position', '-p', 'stall_timeout:=1.0',
          '-p', 'encoder_timeout:=0.0')
def test_a_rotor_that_does_not_advance_is_a_stall_on_diagnostics_and_0_v(harness):
    from sensor_msgs.msg import JointState
    h = harness
    enc = h.probe.create_publisher(JointState, 'encoder', 10)
    h.until(lambda: enc.get_subscription_count() > 0, 5.0, 'subscription')
    h.pos.publish(Float64(data=math.pi))
    h.until(lambda: h.drv.drive.position_command == math.pi, 5.0, 'the command')
    t0 = time.monotonic()               # (before the first push: a bound on the stall time)
    enc.publish(conv.encoder_joint_state(0.0, 0.0, conv.time_msg(0)))   # and never again
    h.until(lambda: np.any(np.asarray(h.out[-1].data)), 5.0, 'the closed loop to push')
    h.until(lambda: h.drv.drive.state == 'stalled', 5.0, 'the stall')
    assert time.monotonic() - t0 >= 1.0 - 0.05          # not before stall_timeout
    assert h.drv.drive.target_rad == 0.0                 # holding where it stalled
    level, message, values = h.diag()
    assert level == conv.DIAG_ERROR and message.startswith('stalled: no progress')
    assert values['stalled'] == 'true'
    h.pos.publish(Float64(data=math.pi))                 # the same command again: still
    h.more(10)
    assert h.drv.drive.state == 'stalled'
    h.pos.publish(Float64(data=math.pi + 0.1))           # a new command: it tries again
    h.until(lambda: h.drv.drive.state == 'running', 5.0, 'a new push')
    assert h.drv.drive.target_rad == math.pi + 0.1


@drv_args('-p', 'output_deadband:=0.3', '-p', 'period:=1.0')
def test_the_output_deadband_publishes_small_voltages_as_zero(harness):
    # the paper's open loop at U = 1 V, Ts = 1 s: over a period, |sin| < 0.3 for about a
    # fifth of the samples; every one of those is 0 V, every other the law's own value
    h = harness
    u = np.array(h.more(120))
    assert np.all((u == 0.0) | (np.abs(u) >= 0.3)), u[(u != 0.0) & (np.abs(u) < 0.3)]
    zero = np.mean(u[:, 0] == 0.0)
    assert 0.1 < zero < 0.3, zero                 # 2 asin(0.3) / pi = 0.19 of a period
    assert np.abs(u).max() <= 1.0 + 1e-12
