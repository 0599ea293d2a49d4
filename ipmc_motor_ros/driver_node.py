"""driver_node: the motor's drive electronics, publishing phase voltages.

A thin node over ``model.drive``: ``open_loop`` plays the paper's eq (7) waveform
(U sin(2 pi t / Ts + phi_k)), ``closed_loop`` commutates on the ``encoder`` topic
(``ClosedLoopDrive``). ``command`` = velocity or position, set by ``velocity_command`` /
``position_command``; with no command the defaults reproduce the paper's drive. The
control timer runs on the node's ROS clock, so with ``use_sim_time:=true`` it follows
the simulator's ``/clock``. See docs/nodes.md.
"""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import SetBool

from .model.drive import ClosedLoopDrive, OpenLoopDrive, OpenLoopPhase
from .model.errors import ConfigError, ModelError
from .model.motor import load_motor_config
from .ros import conversions as conv
from .ros.params import ParamSpec, RefusalCounting, check_changes, declare_all, load_defaults
from .ros.runtime import (
    node_usage,
    run_main,
    startup_diagnostics,
    startup_refusals,
)

NODE_NAME = 'driver_node'

SPECS: tuple[ParamSpec, ...] = (
    ParamSpec('mode', 'string', 'open_loop: eq (7) waveform; closed_loop: encoder '
              'commutation (needs the encoder topic)', choices=('open_loop', 'closed_loop')),
    ParamSpec('command', 'string', 'what velocity_command / position_command set',
              choices=('velocity', 'position')),
    ParamSpec('amplitude', 'double', 'drive amplitude U', 'V', 0.0, 10.0),
    ParamSpec('period', 'double', 'open-loop period Ts (two 90-degree stages per period)',
              's', 0.05, 3600.0),
    ParamSpec('min_period', 'double', 'shortest period a velocity command may ask for '
              '(past the maximum step rate the motor loses steps)', 's', 0.05, 3600.0),
    ParamSpec('phase_offsets', 'double_array', 'eq (7) phase offsets phi_k, one per '
              'actuator', 'rad', elem_low=-2 * math.pi, elem_high=2 * math.pi),
    ParamSpec('direction', 'integer', 'phase order: +1 or -1', '', -1, 1, step=2),
    ParamSpec('ramp_time', 'double', 'amplitude ramp-in over the first seconds of the drive '
              '(waveform time; a re-enable resumes at full amplitude)', 's',
              0.0, 600.0),
    ParamSpec('max_voltage', 'double', 'output limit: every phase voltage is clamped to '
              '+-max_voltage (counted as saturation)', 'V', 0.0, 10.0),
    ParamSpec('control_rate', 'double', 'phase_voltages publish rate (ROS clock)', 'Hz',
              1.0, 1000.0),
    ParamSpec('model_config', 'string', 'motor model the closed loop commutates for '
              '(shipped name or YAML path; must match the sim)'),
    ParamSpec('max_speed', 'double', 'largest |velocity_command| accepted; the closed '
              'loop also clamps its speed reference to it', 'rad/s', 0.0, 100.0),
    ParamSpec('kp', 'double', 'closed loop: proportional gain of the last-stage servo',
              'V/rad', 0.0, 1.0e4),
    ParamSpec('ki', 'double', 'closed loop: integral gain', 'V/(rad s)', 0.0, 1.0e4),
    ParamSpec('kd', 'double', 'closed loop: derivative gain on the speed error', 'V s/rad',
              0.0, 1.0e4),
    ParamSpec('advance', 'double', 'closed loop: commutation advance angle', 'rad',
              -1.0, 1.0),
    ParamSpec('handoff_overlap', 'double', 'closed loop: previous pushers keep pushing this '
              'long after a stage switch', 's', 0.0, 60.0),
    ParamSpec('max_position', 'double', 'largest |position_command| accepted', 'rad',
              0.0, 1.0e6),
    ParamSpec('encoder_timeout', 'double', 'closed loop: no encoder reading for this long '
              '-> 0 V and WARN (0 = off)', 's', 0.0, 3600.0),
    ParamSpec('start_enabled', 'bool', 'publish the drive at start (false: 0 V until '
              '~/enable true)', read_only=True),
)
SPEC_BY_NAME = {s.name: s for s in SPECS}

TOPICS = (
    ('pub', 'phase_voltages', 'std_msgs/Float64MultiArray, N values, V'),
    ('pub', '/diagnostics', 'diagnostic_msgs/DiagnosticArray, 1 Hz'),
    ('sub', 'velocity_command', 'std_msgs/Float64, rad/s'),
    ('sub', 'position_command', 'std_msgs/Float64, rad'),
    ('sub', 'encoder', 'sensor_msgs/JointState (closed_loop)'),
)
SERVICES = (
    ('~/enable', 'std_srvs/SetBool', 'false: 0 V (the open-loop phase stops); true: drive'),
)


def cross_check(v: dict[str, Any]) -> tuple[str, tuple[str, ...]]:
    """Return why a combination of driver_node parameters is not allowed and which, or ''."""
    if v['amplitude'] > v['max_voltage']:
        return (f'amplitude ({v["amplitude"]} V) must be <= max_voltage '
                f'({v["max_voltage"]} V)', ('amplitude', 'max_voltage'))
    return '', ()


#: The QoS of the node's state and command topics.
RELIABLE_10 = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


class DriverNode(RefusalCounting, Node):
    """Drive law -> phase_voltages at control_rate; enable service; 0 V on exit."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._defaults = load_defaults(NODE_NAME, SPECS)
        decl = declare_all(self, SPECS, self._defaults, cross_check)
        self._refused_params = len(decl.refused)
        self._last_refusal = decl.refused[-1] if decl.refused else ''
        self._params_file_refused = startup_refusals()   # dropped --params-file
        for reason in self._params_file_refused:
            self._refuse(reason)
            self.get_logger().error(reason)
        p = decl.values
        cfg = self._try_config(p['model_config'])
        self._model_fallback = isinstance(cfg, str)
        if isinstance(cfg, str):
            self._refuse(cfg)
            self.get_logger().error(f'{cfg}; using {self._defaults["model_config"]!r}')
            from rclpy.parameter import Parameter
            p['model_config'] = self._defaults['model_config']
            self.set_parameters([Parameter('model_config', value=p['model_config'])])
            cfg = self._try_config(p['model_config'])
            if isinstance(cfg, str):
                raise ConfigError(cfg)
        self._config = cfg
        self._n = cfg.n_actuators
        if len(p['phase_offsets']) != self._n:
            self._refuse(f'phase_offsets has {len(p["phase_offsets"])} values, the model '
                         f'{self._n} actuators; using the shipped default')
            p['phase_offsets'] = list(self._defaults['phase_offsets'])
        self._enabled = bool(p['start_enabled'])
        self._rejected: dict[str, int] = {}
        self._last_rejection = ''
        self._speed_cmd: float | None = None
        self._position_cmd: float | None = None
        self._encoder: tuple[float, float] | None = None
        self._encoder_wall: float | None = None
        self._saturated = False
        self._saturated_ticks = 0
        self._ticks = 0
        self._ticks_read = (0, time.monotonic())
        self._t0: float | None = None
        self._last_u = np.zeros(self._n)
        self._state = 'starting'
        self._apply(p, rebuild=True)

        self._pub = self.create_publisher(Float64MultiArray, 'phase_voltages', RELIABLE_10)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics',
                                               RELIABLE_10)
        self.create_subscription(Float64, 'velocity_command', self._on_velocity,
                                 RELIABLE_10)
        self.create_subscription(Float64, 'position_command', self._on_position,
                                 RELIABLE_10)
        self.create_subscription(JointState, 'encoder', self._on_encoder, RELIABLE_10)
        self.create_service(SetBool, '~/enable', self._on_enable)
        self._timer = None
        self._restart_timer()
        self.create_timer(1.0, self._publish_diagnostics, clock=self._steady)
        self._pending_cfg = None
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self.get_logger().info(
            f'{self._p["mode"]} drive, command {self._p["command"]}, U '
            f'{self._p["amplitude"]:g} V, Ts {self._p["period"]:g} s, '
            f'{self._p["control_rate"]:g} Hz, model {cfg.name!r}')

    # ------------------------------------------------------------------ setup
    def _try_config(self, name: str) -> Any:
        try:
            return load_motor_config(name)
        except (ModelError, OSError, ValueError) as exc:
            return f'model_config {name!r}: {exc}'

    def _refuse(self, reason: str) -> None:
        self._refused_params = getattr(self, '_refused_params', 0) + 1
        self._last_refusal = reason

    def _apply(self, p: dict[str, Any], rebuild: bool) -> None:
        old = getattr(self, '_p', None)
        self._p = dict(p)
        self._max_v = float(p['max_voltage'])
        self._max_speed = float(p['max_speed'])
        self._max_pos = float(p['max_position'])
        self._enc_timeout = float(p['encoder_timeout'])
        self._build_open()
        if rebuild or old is None or old['period'] != p['period']:
            prev = getattr(self, '_phase', None)
            if prev is not None and not rebuild:   # keep the phase, new period
                self._phase = prev.with_period(float(p['period']))
            else:
                self._phase = OpenLoopPhase(float(p['period']), self._config.stage_angle_rad)
            self._reapply_command()
        if rebuild or old is None or any(old[k] != p[k] for k in
                                         ('mode', 'command', 'amplitude', 'max_voltage',
                                          'model_config', 'kp', 'ki', 'kd', 'advance',
                                          'handoff_overlap', 'max_speed')):
            self._closed = ClosedLoopDrive(
                self._config, amplitude_v=float(p['amplitude']), max_voltage_v=self._max_v,
                command=p['command'], kp_v_per_rad=float(p['kp']),
                ki_v_per_rad_s=float(p['ki']), kd_v_per_radps=float(p['kd']),
                advance_rad=float(p['advance']),
                handoff_overlap_s=float(p['handoff_overlap']),
                max_speed_radps=float(p['max_speed']))
            self._closed_ready = False   # reset at the next encoder reading

    def _build_open(self) -> None:
        p = self._p
        sign = -1 if (p['command'] == 'velocity' and self._speed_cmd is not None
                      and self._speed_cmd < 0) else 1
        self._open = OpenLoopDrive(
            amplitude_v=float(p['amplitude']), period_s=float(p['period']),
            phase_offsets_rad=tuple(float(x) for x in p['phase_offsets']),
            direction=sign * int(p['direction']), ramp_s=float(p['ramp_time']),
            max_voltage_v=self._max_v)

    def _reapply_command(self) -> None:
        """Give the current command (or the default) to the open and closed loops."""
        phase = getattr(self, '_phase', None)
        p = self._p
        if phase is not None:
            if p['command'] == 'velocity' and self._speed_cmd is not None:
                ts = phase.set_speed(self._speed_cmd, p['min_period'])
                self._build_open()   # the sign of the command is the phase order
                if (p['mode'] == 'open_loop' and math.isfinite(ts)
                        and ts <= p['min_period'] * (1 + 1e-12)):
                    self.get_logger().warn(
                        f'velocity_command {self._speed_cmd:g} rad/s limited to '
                        f'{2.0 * phase.stage_angle_rad / ts:.3g} rad/s by min_period '
                        f'{p["min_period"]:g} s (open loop)', throttle_duration_sec=5.0)
            elif p['command'] == 'position' and self._position_cmd is not None:
                phase.set_position(self._position_cmd, p['min_period'], p['period'])
            else:   # no command: the paper's drive
                phase.rate, phase.stop_at = 1.0, None
        closed = getattr(self, '_closed', None)
        if closed is not None and getattr(self, '_closed_ready', False):
            if p['command'] == 'velocity':
                closed.set_velocity_target(self._speed_cmd if self._speed_cmd is not None
                                           else self._paper_speed())
            elif self._position_cmd is not None:
                closed.set_position_target(self._position_cmd)
            # position mode without a command: hold where the rotor was at reset

    def _paper_speed(self) -> float:
        """Return the mean speed of the paper's drive: two stages per period."""
        return 2.0 * self._config.stage_angle_rad / self._p['period']

    def _restart_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(1.0 / self._p['control_rate'], self._on_control)

    # ------------------------------------------------------------------ inputs
    def _reject(self, chk: Any, topic: str) -> None:
        self._rejected[chk.kind] = self._rejected.get(chk.kind, 0) + 1
        self._last_rejection = chk.reason
        self.get_logger().warn(f'{topic} refused, keeping the last good command: '
                               f'{chk.reason}', throttle_duration_sec=1.0)

    def _on_velocity(self, msg: Any) -> None:
        self._on_setpoint(msg, 'velocity', self._max_speed)

    def _on_position(self, msg: Any) -> None:
        self._on_setpoint(msg, 'position', self._max_pos)

    def _on_setpoint(self, msg: Any, command: str, limit: float) -> None:
        """Take a ``<command>_command`` within +-limit; apply it if that command is active."""
        chk = conv.scalar_from_msg(msg, f'{command}_command', -limit, limit)
        if not chk.ok:
            return self._reject(chk, f'{command}_command')
        if command == 'velocity':
            self._speed_cmd = chk.value
        else:
            self._position_cmd = chk.value
        if self._p['command'] == command:
            self._reapply_command()

    def _on_encoder(self, msg: Any) -> None:
        chk = conv.encoder_from_msg(msg)
        if not chk.ok:
            return self._reject(chk, 'encoder')
        self._encoder = chk.value
        self._encoder_wall = time.monotonic()

    # ------------------------------------------------------------------ output
    def _law(self, t: float) -> np.ndarray:
        if not self._enabled:
            self._state = 'disabled'
            self._phase.hold(t)
            return np.zeros(self._n)
        if self._p['mode'] == 'open_loop':
            t_eff = self._phase.advance(t)
            self._state = 'running'
            return np.asarray(self._open.voltages(t_eff), dtype=float)
        if self._encoder is None:
            self._state = 'waiting for encoder'
            return np.zeros(self._n)
        if (self._enc_timeout > 0.0
                and time.monotonic() - self._encoder_wall > self._enc_timeout):
            if self._state != 'encoder timed out':
                self.get_logger().warn(f'no encoder reading for {self._enc_timeout:g} s; '
                                       'applying 0 V')
            self._state = 'encoder timed out'
            return np.zeros(self._n)
        if not self._closed_ready:     # start the commutation where the rotor is
            self._closed.reset(self._encoder[0])
            self._closed_ready = True
            self._reapply_command()
        self._state = 'running'
        return np.asarray(self._closed.voltages(t, *self._encoder), dtype=float)

    def _on_control(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        if self._t0 is None:
            self._t0 = now
        t = now - self._t0
        try:
            u = self._law(t)
        except ModelError as exc:
            self.get_logger().error(f'drive law failed: {exc}', throttle_duration_sec=1.0)
            u = np.zeros(self._n)
        if u.shape != (self._n,) or not np.all(np.isfinite(u)):
            self.get_logger().error(f'drive law gave {u!r}; publishing 0 V',
                                    throttle_duration_sec=1.0)
            u = np.zeros(self._n)
        u, self._saturated = conv.clamp_voltages(u, self._max_v)
        self._saturated_ticks += int(self._saturated)
        self._last_u = u
        self._pub.publish(conv.actuator_array(u, self._n, name='phase_voltages'))
        self._ticks += 1

    def on_shutdown(self) -> None:
        """Publish 0 V once (called by main before the node is destroyed)."""
        self._pub.publish(conv.actuator_array(np.zeros(self._n), self._n))
        # reliable: wait (bounded) until the subscribers have it, the process exits next
        from rclpy.duration import Duration
        acked = self._pub.wait_for_all_acked(Duration(seconds=1.0))
        self.get_logger().info('shutdown: published 0 V'
                               + ('' if acked else ' (not acknowledged within 1 s)'))

    def _on_enable(self, request: Any, response: Any) -> Any:
        self._enabled = bool(request.data)
        response.success = True
        response.message = 'enabled' if self._enabled else 'disabled: 0 V'
        self.get_logger().info(response.message)
        return response

    # ------------------------------------------------------------------ diagnostics
    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        n0, t0 = self._ticks_read
        rate = (self._ticks - n0) / (now - t0) if now > t0 else 0.0
        self._ticks_read = (self._ticks, now)
        level, msgs = conv.DIAG_OK, [self._state]
        if self._state in ('encoder timed out', 'waiting for encoder'):
            level = conv.DIAG_WARN
        if self._saturated:
            level = max(level, conv.DIAG_WARN)
            msgs.append('voltage saturated')
        level = startup_diagnostics(level, msgs, self._model_fallback,
                                    self._params_file_refused, conv.DIAG_ERROR)
        n_rej = sum(self._rejected.values())
        values = {
            'mode': self._p['mode'], 'command': self._p['command'],
            'enabled': self._enabled, 'state': self._state,
            'control_rate_hz': rate,
            'velocity_command_radps': self._speed_cmd if self._speed_cmd is not None
            else 'none',
            'position_command_rad': self._position_cmd if self._position_cmd is not None
            else 'none',
            'open_loop_angle_rad': self._phase.open_loop_angle(),
            'encoder_age_s': (now - self._encoder_wall) if self._encoder_wall else -1.0,
            'voltage_saturated': self._saturated,
            'saturated_ticks': self._saturated_ticks,
            'phase_voltages_v': ' '.join(f'{x:.4g}' for x in self._last_u),
            'commands_rejected': n_rej, 'last_rejection': self._last_rejection,
            'parameters_refused': self._refused_params,
            'last_parameter_refusal': self._last_refusal,
            'model_config': self._config.name,
        }
        for kind, cnt in sorted(self._rejected.items()):
            values[f'rejected_{kind}'] = cnt
        status = conv.diagnostic_status(f'{self.get_name()}: motor drive', level,
                                        '; '.join(msgs), 'ipmc_motor_drive', values)
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self.get_clock().now().to_msg()
        self._pub_diag.publish(arr)

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, params: list[Any]) -> Any:
        merged, reason = check_changes(SPEC_BY_NAME, self._p, params, cross_check)
        self._pending_cfg = None
        if not reason and merged['model_config'] != self._p['model_config']:
            cfg = self._try_config(merged['model_config'])
            if isinstance(cfg, str):
                reason = cfg
            elif cfg.n_actuators != self._n:
                reason = (f'model_config {merged["model_config"]!r} has '
                          f'{cfg.n_actuators} actuators, the node drives {self._n}')
            else:
                self._pending_cfg = cfg
        if not reason and len(merged['phase_offsets']) != self._n:
            reason = (f'phase_offsets: {len(merged["phase_offsets"])} values, expected '
                      f'{self._n}')
        # (a refusal is counted and logged by RefusalCounting, with rclpy's own)
        return SetParametersResult(successful=not reason, reason=reason)

    def _on_parameter_refused(self, reason: str) -> None:
        self._refuse(reason)
        self.get_logger().warn(f'parameter change refused: {reason}',
                               throttle_duration_sec=1.0)

    def _after_set_parameters(self, params: list[Any]) -> None:
        merged, _ = check_changes(SPEC_BY_NAME, self._p, params)
        rebuild = self._pending_cfg is not None
        if rebuild:
            self._config = self._pending_cfg
            self._pending_cfg = None
        rate_changed = merged['control_rate'] != self._p['control_rate']
        self._apply(merged, rebuild=rebuild)
        if rate_changed:
            self._restart_timer()
        self.get_logger().info('parameters set: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in params))



def usage() -> str:
    """Return the ``--help`` text."""
    return node_usage(NODE_NAME, __doc__, SPECS, TOPICS, SERVICES)


def main(args: list[str] | None = None) -> int:
    """Console script entry: ``driver_node [--help] [--ros-args ...]``."""
    return run_main(args, usage, DriverNode)


if __name__ == '__main__':
    sys.exit(main())
