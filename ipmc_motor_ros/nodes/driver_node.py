"""driver_node: the motor's drive electronics, publishing phase voltages.

A thin node over ``model.drive``: ``open_loop`` plays the paper's eq (7) waveform
(U sin(2 pi t / Ts + phi_k)), ``closed_loop`` commutates on the ``encoder`` topic
(``ClosedLoopDrive``). ``command`` = velocity or position, set by ``velocity_command`` /
``position_command``; with no command the defaults reproduce the paper's drive. The
control timer runs on the node's ROS clock, so with ``use_sim_time:=true`` it follows
the simulator's ``/clock``. See docs/nodes.md.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import SetBool
from trajectory_msgs.msg import JointTrajectory

from ..model import drive as dr
from ..model.errors import ModelError
from ..ros import conversions as conv
from ..ros import drive_inputs as di
from ..ros.drive_report import DriveCounters, drive_values, state_change
from ..ros.health import drive_health
from ..ros.interfaces import DRIVER_SERVICES, DRIVER_TOPICS
from ..ros.lifecycle import ManagedNode
from ..ros.params import RefusalCounting, declare_all, try_config
from ..ros.qos import RELIABLE_10, STATE
from ..ros.runtime import node_usage, run_main
from ..settings.driver import DriverSettings

NODE_NAME = 'driver_node'

#: The parameters: the fields of DriverSettings (settings/driver.py).
SPECS = DriverSettings.specs()



class DriverNode(RefusalCounting, ManagedNode):
    """A MotorDrive on the ROS graph: phase_voltages at control_rate, enable, 0 V on exit."""

    def __init__(self, *, autostart: bool = True, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, autostart=autostart, **kwargs)

    def _build(self) -> None:
        """Declare the parameters, load the model, create the topics, services and timers."""
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        decl = declare_all(self, DriverSettings, DriverSettings.shipped_defaults(),
                           load_config=try_config)
        self.settings: DriverSettings = decl.settings
        self._count = self.refusals = DriveCounters(parameters_refused=self.refused_early)
        self._drive = dr.MotorDrive(decl.config, self.settings.drive)
        self._drive.enabled = self.settings.start_enabled
        self._n = self._drive.n_phases
        self._inputs = di.DriveInputs(self._drive, self._count,
                                      self.settings.joint_prefix + conv.ROTOR_JOINT)
        self._ticks_read = (0, time.monotonic())
        self._t0: float | None = None
        self._last_u = np.zeros(self._n)
        self._following = False

        self._pub = self.create_publisher(Float64MultiArray, 'phase_voltages', STATE)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics',
                                               RELIABLE_10)
        self.create_subscription(Float64, 'velocity_command', self._on_velocity,
                                 RELIABLE_10)
        self.create_subscription(Float64, 'position_command', self._on_position,
                                 RELIABLE_10)
        self.create_subscription(JointState, 'encoder', self._on_encoder, RELIABLE_10)
        self.create_subscription(JointState, 'joint_commands', self._on_joint_command,
                                 RELIABLE_10)
        self.create_subscription(JointTrajectory, 'joint_trajectory', self._on_trajectory,
                                 RELIABLE_10)
        self._pub_err = self.create_publisher(Float64, '~/tracking_error', RELIABLE_10)
        self.create_service(SetBool, '~/enable', self._on_enable)
        self._timer = None
        self._restart_timer()
        self.create_timer(1.0, self._publish_diagnostics, clock=self._steady)
        self._change: tuple[Any, Any, str] = (None, None, '')
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self.get_logger().info(
            f'{self.settings.mode} drive, command {self.settings.command}, U '
            f'{self.settings.amplitude_v:g} V, Ts {self.settings.period_s:g} s, '
            f'{self.settings.control_rate_hz:g} Hz, model {self._drive.config.name!r}')

    @property
    def commands_rejected(self) -> int:
        """Return how many commands and encoder readings were refused so far."""
        return sum(self._count.rejected.values())

    @property
    def drive(self) -> dr.MotorDrive:
        """Return the drive the node runs (read it; change it through the parameters)."""
        return self._drive

    # ------------------------------------------------------------------ setup
    def _restart_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(1.0 / self.settings.control_rate_hz, self._on_control)

    def _say(self, *said: tuple[str, str]) -> None:
        for level, line in said:
            if level == 'refused':
                self.get_logger().warn(line, throttle_duration_sec=1.0)
            elif level == 'warn':
                self.get_logger().warn(line, throttle_duration_sec=5.0)
            elif level == 'info':
                self.get_logger().info(line)
            elif level == 'error':
                self.get_logger().error(line, throttle_duration_sec=1.0)

    # ------------------------------------------------------------------ inputs
    def _on_velocity(self, msg: Any) -> None:
        self._say(self._inputs.velocity(msg, self.settings))

    def _on_position(self, msg: Any) -> None:
        self._say(self._inputs.position(msg, self.settings))

    def _on_joint_command(self, msg: Any) -> None:
        self._say(self._inputs.joint_command(msg, self.settings))

    def _on_trajectory(self, msg: Any) -> None:
        said = self._inputs.trajectory(
            msg, self.settings, active=self._active, drive_time_s=self._drive_time(),
            now_s=self.get_clock().now().nanoseconds * 1e-9)
        self._following = self._following or said[-1][0] == 'info'
        self._say(*said)

    def _on_encoder(self, msg: Any) -> None:
        self._say(self._inputs.encoder(msg, time.monotonic()))

    def _drive_time(self) -> float:
        now = self.get_clock().now().nanoseconds * 1e-9
        if self._t0 is None:
            self._t0 = now
        return now - self._t0

    # ------------------------------------------------------------------ output
    def set_active(self, active: bool) -> None:
        """Drive (True), or publish 0 V once and then nothing (False: a managed node).

        The sim keeps its last good command, 0 V. While inactive the drive's time runs on
        and the open-loop phase is held.
        """
        if not active and self._active:
            self._enabled_when_active = self._drive.enabled
            self._drive.enabled = False
            self.publish_zero()
        elif active and not self._active:
            self._drive.enabled = getattr(self, '_enabled_when_active',
                                          self.settings.start_enabled)
        self._active = bool(active)

    def _waiting_for_encoder(self) -> bool:
        return self.settings.wait_for_encoder and self._drive.encoder is None

    def _on_control(self) -> None:
        if self._waiting_for_encoder():      # the drive's time starts with the motor
            return
        t = self._drive_time()
        if not self._active:                 # inactive: the phase held, nothing published
            self._drive.voltages(t)
            return
        wall = self._inputs.encoder_wall_s
        age = None if wall is None else time.monotonic() - wall
        before = self._drive.state
        try:
            u = self._drive.voltages(t, age)
            law_saturated = self._drive.saturated
        except ModelError as exc:
            self.get_logger().error(f'drive law failed: {exc}', throttle_duration_sec=1.0)
            u, law_saturated = np.zeros(self._n), False
        level, line = state_change(before, self._drive, self.settings)
        if level == 'warn':
            self.get_logger().warn(line)
        elif level == 'error':
            self.get_logger().error(line)
        u, bad = di.shape_output(u, self._n, self.settings, self._count, law_saturated)
        if bad:
            self.get_logger().error(bad, throttle_duration_sec=1.0)
        self._last_u = u
        self._pub.publish(conv.actuator_array(u, self._n, name='phase_voltages'))
        if self._following:
            self._pub_err.publish(Float64(data=float(self._drive.tracking_error_rad)))
            if self._drive.trajectory is None:
                self._following = False
                tr = self._drive.tracking
                self.get_logger().info(
                    f'trajectory done: tracking error RMS {tr.rms_rad:.4g} rad, max '
                    f'{tr.max_abs_rad:.4g} rad, last {tr.last_rad:.4g} rad; holding '
                    f'{self._drive.position_command:.4g} rad')

    def _teardown(self) -> None:
        """Drop the drive (cleanup); the next configure starts as at first."""
        self._drive = self.refusals = None
        self.__dict__.pop('_enabled_when_active', None)   # the next configure: start_enabled

    def publish_zero(self) -> None:
        """Publish 0 V once and wait (bounded) until the subscribers have it."""
        self._pub.publish(conv.actuator_array(np.zeros(self._n), self._n))
        # reliable: wait (bounded) until the subscribers have it, the process exits next
        from rclpy.duration import Duration
        acked = self._pub.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info('published 0 V'
                               + ('' if acked else ' (not acknowledged within 1 s)'))

    def _on_enable(self, request: Any, response: Any) -> Any:
        self._drive.enabled = bool(request.data)
        if self._drive.enabled:
            self._drive.clear_stall()
        response.success = True
        response.message = 'enabled' if self._drive.enabled else 'disabled: 0 V'
        self.get_logger().info(response.message)
        return response

    # ------------------------------------------------------------------ diagnostics
    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        now = time.monotonic()
        n0, t0 = self._ticks_read
        rate = (self._count.ticks - n0) / (now - t0) if now > t0 else 0.0
        self._ticks_read = (self._count.ticks, now)
        values = drive_values(
            self._drive, self.settings, self._count,
            state='waiting for encoder' if self._waiting_for_encoder() else self._drive.state,
            rate_hz=rate, last_u=self._last_u,
            encoder_age_s=(now - self._inputs.encoder_wall_s) if self._inputs.encoder_wall_s
            else -1.0)
        level, message = drive_health(values)
        self._pub_diag.publish(conv.diagnostic_array(
            self.get_fully_qualified_name(), 'motor drive', 'ipmc_motor_drive', level,
            message, values, self.get_clock().now().to_msg()))

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, params: list[Any]) -> Any:
        self._change = di.judge_change(self.settings, params, self._n)
        # (a refusal is counted and logged by RefusalCounting, with rclpy's own)
        return SetParametersResult(successful=not self._change[2], reason=self._change[2])

    def _after_set_parameters(self, params: list[Any]) -> None:
        (new, cfg, _), self._change = self._change, (None, None, '')
        assert new is not None          # (judged by _on_set_parameters just before)
        rate_changed = new.control_rate_hz != self.settings.control_rate_hz
        self.settings = new
        self._say(self._inputs.warned(self._drive.configure(new.drive, cfg)))
        if rate_changed:
            self._restart_timer()
        self.get_logger().info('parameters set: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in params))


def usage() -> str:
    """Return the ``--help`` text."""
    return node_usage(NODE_NAME, __doc__, SPECS, DRIVER_TOPICS, DRIVER_SERVICES)


def main(args: list[str] | None = None) -> int:
    """Console script entry: ``driver_node [--help] [--ros-args ...]``."""
    return run_main(args, usage, DriverNode)


if __name__ == '__main__':
    sys.exit(main())
