"""sim_node: the simulated IPMC rotary motor on the ROS graph.

A thin node over ``model.motor.MotorSimulator``: one steady-clock timer drives publish
ticks (``publish_rate``, in simulated time); each tick advances the model by
``physics_rate / publish_rate`` physics substeps in one compiled call with the phase
voltages held, then publishes the state with one stamp. ``real_time_factor`` 1.0 follows
the wall clock (stamps = ROS time now); any other value publishes ``/clock`` once per tick
and stamps with the simulated time (0 = as fast as possible). See docs/nodes.md.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from typing import Any, Sequence

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from ..model.drive import Encoder
from ..model.errors import ModelError, SimulationError
from ..model.faults import HEALTHY, CommandDelay, FaultyEncoder
from ..model.motor import PENETRATION_LIMIT_M, MotorSimulator, load_motor_config
from ..model.scales import BackDrive, implausible, load_torque_limit_nm, state_limits
from ..model.state_fields import default_actuator_names
from ..ros import conversions as conv
from ..ros import fault_params as fp
from ..ros import signals
from ..ros.fault_params import fault_check
from ..ros.health import sim_health
from ..ros.lifecycle import ManagedNode
from ..ros.markers import MotorMarkers
from ..ros.pacing import DIAGNOSTICS_PERIOD_S, STALE_EVENT_S, Pacer, RateCounter
from ..ros.params import (
    ParamSpec,
    RefusalCounting,
    StartupError,
    check_changes,
    declare_all,
    settings_change,
)
from ..ros.qos import LATCHED, MARKERS, RELIABLE_10, STATE
from ..ros.runtime import node_usage, run_main
from ..ros.urdf import robot_description
from ..ros.watchdog import CommandWatchdog
from ..settings.sim import SimSettings, load_torque_check

NODE_NAME = 'sim_node'

#: A start that has not loaded the compiled kernels after this long is compiling them.
COMPILE_NOTICE_S = 2.0

#: The parameters: the fields of SimSettings (settings/sim.py), then per actuator its
#: faults (ros/fault_params.py), named by actuator_names.
SPECS = SimSettings.specs()

TOPICS = (
    ('pub', 'joint_states', 'sensor_msgs/JointState: rotor_joint rad, rad/s, N m'),
    ('pub', 'actuator_currents', 'std_msgs/Float64MultiArray, A'),
    ('pub', 'actuator_curvatures', 'std_msgs/Float64MultiArray, 1/m'),
    ('pub', 'actuator_voltages', 'std_msgs/Float64MultiArray, V (applied)'),
    ('pub', 'actuator_states', 'sensor_msgs/JointState: tip deflection m, tip velocity m/s, '
     'contact force N'),
    ('pub', 'encoder', 'sensor_msgs/JointState: quantised rotor_joint angle, speed estimate'),
    ('pub', 'visualization', 'visualization_msgs/MarkerArray'),
    ('pub', 'robot_description', 'std_msgs/String: the URDF (transient local)'),
    ('pub', '/clock', 'rosgraph_msgs/Clock (when real_time_factor != 1)'),
    ('pub', '/diagnostics', 'diagnostic_msgs/DiagnosticArray, 1 Hz'),
    ('sub', 'phase_voltages', 'std_msgs/Float64MultiArray, N values, V'),
)
SERVICES = (
    ('~/reset', 'std_srvs/Trigger', 'back to the initial state (the clock keeps running)'),
    ('~/pause', 'std_srvs/SetBool', 'true: pause the physics, false: resume'),
)


def model_check(settings: SimSettings, config: Any) -> str:
    """Return why sim_node settings do not fit the motor model ``config``, or ''."""
    return load_torque_check(settings.load_torque_nm, config)


def resolve_names(names: Sequence[str], defaults: dict[str, Any], sim: Any,
                  log: Any = None) -> list[str]:
    """Return the actuator names: ``actuator_names``, or the shipped pattern for ``sim``.

    StartupError when a user's actuator_names does not have one entry per actuator.
    """
    n = sim.n_actuators
    names = list(names)
    if len(names) != n:
        if names != list(defaults['actuator_names']):
            raise StartupError(f'parameters refused: actuator_names has {len(names)} '
                               f'entries, the model {sim.config.name!r} {n} actuators')
        names = default_actuator_names(n)                # the shipped names' pattern
        if log is not None:
            log.info(f'actuators named {", ".join(names)}')
    return names


class SimNode(RefusalCounting, ManagedNode):
    """The simulated motor: physics in substeps of the publish tick, state topics.

    ``autostart=True`` (sim_node): configured and active once constructed; False
    (sim_lifecycle_node): a lifecycle node, unconfigured (ros/lifecycle.py).
    """

    def __init__(self, *, autostart: bool = True, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, autostart=autostart, **kwargs)

    def _build(self) -> None:
        """Declare the parameters, load the model, create the topics, services and timers."""
        self._delay = None               # (a managed node configured again: all anew)
        self._encoder_params = None
        self._faults_text = None         # (None: no faults said yet)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._defaults = SimSettings.shipped_defaults()
        t_compile = time.monotonic()
        # the model's build and the kernels' compile (about a minute without a compiled
        # cache for this copy of the package): said while it runs, not only after; a
        # Ctrl-C ends the process at once (signals.interruptible: numba's compiler must
        # not be cut short by an exception)
        notice = threading.Timer(COMPILE_NOTICE_S, lambda: self.get_logger().warn(
            'compiling the motor kernels (no compiled cache for this copy of the package; '
            'about a minute, once: python -m ipmc_motor_ros.model.warmup after installing '
            'does it ahead) ...'))
        notice.daemon = True
        notice.start()
        self._building = True            # (_try_load: the model's build interruptible)
        try:
            decl = declare_all(
                self, SimSettings, self._defaults, fault_check, load_model=self._try_load,
                model_check=model_check, more_prefix=fp.PREFIX,
                more_specs=lambda values, sim: self._fault_specs(
                    resolve_names(values['actuator_names'], self._defaults, sim)))
            sim = decl.model
            with signals.interruptible(cleanup=self.context.try_shutdown,
                                       what='the kernels\' compile'):
                sim.advance(sim.config.time_step_s, 1, np.zeros(sim.n_actuators))
        finally:
            self._building = False
            notice.cancel()
        sim.reset()
        took = time.monotonic() - t_compile
        if took > COMPILE_NOTICE_S:
            self.get_logger().warn(f'compiling the motor kernels took {took:.0f} s')
        self.settings: SimSettings = decl.settings
        self._refused_params = 0
        self._errors: list[str] = []
        n = sim.n_actuators
        self._names = resolve_names(self.settings.actuator_names, self._defaults, sim,
                                    self.get_logger())
        self._spec_by_name = {s.name: s for s in decl.specs}
        #: the per-actuator faults (fault.<actuator>.<leaf>), by parameter name
        self._actuator_faults = {k: v for k, v in decl.values.items()
                                 if k not in self.settings.params()}
        self._describe_load_range(sim.config)
        self._joint = self.settings.joint_prefix + conv.ROTOR_JOINT
        self._install_model(sim)

        # command state (hot path reads these attributes, never get_parameter)
        self._cmd = np.zeros(n)
        self._n_cmd = 0
        self._rejected: dict[str, int] = {}
        self._last_rejection = ''
        self._saturated_now = False
        self._saturated_ticks = 0
        self._watchdog = CommandWatchdog(0.0)
        self._sim_errors = 0
        self._paused = self.settings.start_paused
        self._apply_settings(self.settings)

        self._pub_js = self.create_publisher(JointState, 'joint_states', STATE)
        self._pub_arr = {t: self.create_publisher(Float64MultiArray, t, STATE)
                         for t in ('actuator_currents', 'actuator_curvatures',
                                   'actuator_voltages')}
        self._pub_act = self.create_publisher(JointState, 'actuator_states', STATE)
        self._pub_enc = self.create_publisher(JointState, 'encoder', STATE)
        self._pub_vis = self.create_publisher(MarkerArray, 'visualization',
                                              MARKERS)
        self._pub_desc = (self.create_publisher(String, 'robot_description', LATCHED)
                          if self.settings.publish_robot_description else None)
        self._publish_description()
        self._tick_end = -math.inf      # when the last tick callback ended
        self._pub_clock = None          # advertised only while it is published
        self._still_clock = -math.inf   # when /clock was last published standing still
        self._clock_rivals_logged: set[str] = set()
        self._advertise_clock()
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics',
                                               RELIABLE_10)
        self.create_subscription(Float64MultiArray, 'phase_voltages', self._on_voltages,
                                 RELIABLE_10)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)

        # (a managed node's hold starts when it is activated: set_active)
        self._hold_until = None
        self._hold_armed = self.settings.wait_for_subscribers_s > 0
        if self._active:
            self._arm_hold()
        now = self._now()
        self._rate_ticks = RateCounter(now)
        self._rate_steps = RateCounter(now)
        self._rate_sim = RateCounter(now)
        self._sim_total = 0.0
        self._last_vis = -math.inf
        self._timer = None
        self._restart_timer()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=self._steady)
        self._pending_sim = None
        self._live = None
        if self.settings.live:
            self._start_live()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        self.get_logger().info(
            f'model {self._sim.config.name!r}, {n} actuators, physics '
            f'{self.settings.physics_rate_hz:g} Hz, publish {self.settings.publish_rate_hz:g} Hz, '
            f'real_time_factor {self._rtf:g}')

    # ------------------------------------------------------------------ setup
    def _start_live(self) -> None:
        """Start the live view's server (StartupError when it cannot listen)."""
        from ..live import sdk_missing
        why = sdk_missing()
        if why:
            raise StartupError(f'parameters refused: live: {why}')
        from ..live.server import LiveError, LiveServer

        def log(level: str, text: str) -> None:
            # (one call site per severity: rclpy refuses two at one)
            if level == 'info':
                self.get_logger().info(f'live view: {text}')
            elif level == 'warn':
                self.get_logger().warn(f'live view: {text}', throttle_duration_sec=0.2)
            else:
                self.get_logger().error(f'live view: {text}', throttle_duration_sec=0.2)

        self._driver_link = None
        if self.settings.live_driver:
            from ..ros.live_drive import DriverLink
            self._driver_link = DriverLink(
                self, self.settings.live_driver,
                report=lambda text: self._live and self._live.report(text),
                changed=lambda: self._live and self._live.publish_values())
        try:
            s = self.settings
            self._live = LiveServer(
                live_controls(self, self._driver_link), host=s.live_host, port=s.live_port,
                name=self.get_fully_qualified_name(), frame_id=self._markers.frame_id,
                log=log, namespace=self.get_namespace(), state_rate_hz=s.live_rate_hz,
                scene_rate_hz=s.live_scene_rate_hz)
        except LiveError as exc:
            raise StartupError(f'parameters refused: live: {exc}') from None
        self.create_timer(0.05, self._serve_live, clock=self._steady)
        self.get_logger().info(f'live view on ws://{self.settings.live_host}:{self._live.port} '
                               '(Foxglove: Open connection, Foxglove WebSocket)')

    def _serve_live(self) -> None:
        if self._live is not None:
            self._live.serve()
        if self._driver_link is not None:
            self._driver_link.poll(time.monotonic())

    def stop_live(self) -> None:
        """Stop the live view's server, if it runs (at shutdown and cleanup)."""
        if getattr(self, '_live', None) is not None:
            self._live.stop()
            self._live = None

    def destroy_node(self) -> None:
        """Stop the live view, then destroy the node."""
        self.stop_live()
        super().destroy_node()

    def _teardown(self) -> None:
        """Stop the live view and drop the model (cleanup)."""
        self.stop_live()
        self._sim = self._pending_sim = self._markers = None

    @staticmethod
    def _fault_specs(names: list[str]) -> tuple[list[ParamSpec], dict[str, Any]]:
        return fp.actuator_fault_specs(names), fp.actuator_fault_defaults(names)

    def _try_load(self, name: str) -> Any:
        """Return ``(MotorSimulator, MotorConfig)`` for ``name``, or why it cannot be built."""
        try:                             # (at start only: never in an executor callback)
            with signals.interruptible(enabled=getattr(self, '_building', False),
                                       cleanup=self.context.try_shutdown,
                                       what='the model\'s build'):
                sim = MotorSimulator(load_motor_config(name))
            return sim, sim.config
        except (ModelError, OSError, ValueError) as exc:
            return f'model_config {name!r}: {exc}'

    def _install_model(self, sim: Any) -> None:
        self._sim = sim
        self._n = sim.n_actuators
        self._state = sim.state
        self._t_offset = getattr(self, '_t_offset', 0.0) + getattr(self, '_t_model', 0.0)
        self._t_model = 0.0
        self._stopped = ''               # why the physics stopped (an implausible state)

    def _apply_settings(self, s: SimSettings) -> None:
        self.settings = s
        self._rtf = s.real_time_factor
        self._wall_driven = self._rtf == 1.0
        self._substeps = s.substeps
        self._tick_s = 1.0 / s.publish_rate_hz
        self._dt = self._tick_s / self._substeps
        self._watchdog.set_timeout(s.command_timeout_s)
        self._vis_period = (1.0 / s.visualization_rate_hz if s.visualization_rate_hz > 0
                            else math.inf)
        full = s.visualization_full_mesh
        if getattr(self, '_markers', None) is None or self._markers.full_mesh != full:
            self._markers = MotorMarkers(full, s.frame_id or f'{s.joint_prefix}motor')
        self._sim.load_torque_nm = s.load_torque_nm
        self._limits = state_limits(self._sim.config, s.load_torque_nm, s.max_voltage_v)
        self._back_drive = BackDrive()   # a new load or a reset: a new history
        if self._encoder_params != s.encoder:  # (a new encoder: a new history)
            self._encoder_params = s.encoder
            self._encoder = FaultyEncoder(
                Encoder(counts_per_rev=s.encoder_counts_per_rev,
                        noise_counts=s.encoder_noise_counts, seed=s.encoder_seed,
                        velocity_filter_s=s.encoder_velocity_filter_s),
                seed=s.encoder_seed + 1)
        self._apply_faults()

    def _apply_faults(self) -> None:
        """Inject the ``fault.*`` parameters' faults (the model's, the encoder's, the delay)."""
        faults = self.settings.faults(fp.actuator_faults(self._actuator_faults, self._names))
        before = self._sim.faults
        self._sim.set_faults(faults)
        self._encoder.set_fault(faults.encoder)
        if self._delay is None:
            self._delay = CommandDelay(faults.command_delay_s, self._cmd)
        else:
            self._delay.set_delay(faults.command_delay_s)
        text = faults.describe(self._names)
        if faults != before or self._faults_text is None:
            if text:
                self.get_logger().warn(f'faults injected: {text}')
            elif self._faults_text:
                self.get_logger().info('faults cleared: the motor is healthy')
        self._faults_text = text

    def _describe_load_range(self, config: Any) -> None:
        """Give load_torque the range of ``config``: +- its blocking torque."""
        from rcl_interfaces.msg import FloatingPointRange
        limit = load_torque_limit_nm(config)
        d = SimSettings.field_of('load_torque').spec.descriptor()
        d.floating_point_range = [FloatingPointRange(from_value=-limit, to_value=limit,
                                                     step=0.0)]
        d.description += f' (+-{limit:.3g} N m: the blocking torque of {config.name!r})'
        self.set_descriptor('load_torque', d)

    def _publish_description(self) -> None:
        """Publish the model's URDF; its joint is joint_states' ``rotor_joint``.

        With ``joint_prefix`` on its names. Under the launch file several motors run
        robot_state_publisher with ``frame_prefix`` (``<ns>/``) and sim_node with
        ``frame_id`` ``<ns>/motor`` instead.
        """
        if self._pub_desc is not None:
            self._pub_desc.publish(String(data=robot_description(
                self._sim.config, prefix=self.settings.joint_prefix)))

    def _advertise_clock(self) -> None:
        """Have a /clock publisher exactly when the simulated time is not the wall clock.

        (An advertised /clock that never publishes leaves a use_sim_time node waiting.)
        """
        want = not self._wall_driven and self._active
        if want and self._pub_clock is None:
            self._pub_clock = self.create_publisher(ClockMsg, '/clock', STATE)
        elif not want and self._pub_clock is not None:
            self.destroy_publisher(self._pub_clock)
            self._pub_clock = None

    def _restart_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._pacer = Pacer(self._tick_s, self._rtf)
        self._timer = self.create_timer(self._pacer.timer_period_s, self._on_tick,
                                        clock=self._steady)
        self._pacer.start(self._now())

    def _now(self) -> float:
        return time.monotonic()

    @property
    def simulator(self) -> MotorSimulator:
        """Return the simulator the node steps (read it; change it through the parameters)."""
        return self._sim

    @property
    def substeps(self) -> int:
        """Return the physics steps per publish tick."""
        return self._substeps

    @property
    def ticks_published(self) -> int:
        """Return how many state ticks the node has published."""
        return self._rate_ticks.count

    @property
    def commands_rejected(self) -> int:
        """Return how many phase_voltages commands were refused so far."""
        return sum(self._rejected.values())

    @property
    def sim_time_s(self) -> float:
        """Return the node's simulated time (monotonic across resets and reloads)."""
        return self._t_offset + self._t_model

    def _count_refusal(self, reason: str) -> None:
        self._errors.append(reason)
        del self._errors[:-20]

    # ------------------------------------------------------------------ hot path
    def _on_voltages(self, msg: Any) -> None:
        chk = conv.voltages_from_msg(msg, self._n, self.settings.reject_voltage_v)
        if not chk.ok:
            self._rejected[chk.kind] = self._rejected.get(chk.kind, 0) + 1
            self._last_rejection = chk.reason
            self.get_logger().warn(f'command refused, keeping the last good one: '
                                   f'{chk.reason}', throttle_duration_sec=1.0)
            return
        cmd, self._saturated_now = conv.clamp_voltages(chk.value, self.settings.max_voltage_v)
        self._delay.send(self.sim_time_s, cmd)
        self._watchdog.command(self._now(), self.sim_time_s)
        self._n_cmd += 1

    def _applied_voltages(self, now: float) -> np.ndarray:
        self._cmd = self._delay.at(self.sim_time_s)     # (fault.command_delay: a late one)
        apply, tripped = self._watchdog.check(now, self.sim_time_s)
        if tripped:
            self.get_logger().warn(
                f'watchdog: no valid phase_voltages for {self._watchdog.age_s(now):.3f} s '
                f'(command_timeout {self.settings.command_timeout_s:g} s); applying 0 V')
        return self._cmd if apply else np.zeros(self._n)

    def _arm_hold(self) -> None:
        """Start the wait_for_subscribers deadline (once: at start, or the first activate)."""
        if self._hold_armed:
            self._hold_armed = False
            self._hold_until = time.monotonic() + self.settings.wait_for_subscribers_s

    def set_active(self, active: bool) -> None:
        """Run physics and publish (True), or neither (False: a managed node inactive)."""
        self._active = bool(active)
        if self._active:
            self._arm_hold()
        self._pacer.start(self._now())       # no catching up on the time spent inactive
        self._advertise_clock()              # /clock only while it is published

    def _held(self) -> bool:
        """Whether the start is still held for a recorder (wait_for_subscribers).

        Held until one node subscribes to every state topic (and /clock when published) and
        every writer has matched every reader the graph shows: robot_state_publisher on
        joint_states or a driver on encoder alone do not start it.
        """
        if self._hold_until is None:
            return False
        pubs = {'joint_states': self._pub_js, 'actuator_states': self._pub_act,
                'encoder': self._pub_enc, **self._pub_arr}
        if self._pub_clock is not None:
            pubs['/clock'] = self._pub_clock
        readers = None
        matched = True
        for pub in pubs.values():
            info = self.get_subscriptions_info_by_topic(pub.topic_name)
            subs = {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in info}
            readers = subs if readers is None else readers & subs
            # (every reader the graph shows also matched by the writer: a message published
            # before the match would reach the recorder late or not at all)
            matched = matched and pub.get_subscription_count() >= len(info)
        if readers and matched:
            self.get_logger().info(f'{", ".join(sorted(readers))} subscribes to every state '
                                   'topic: starting')
        elif time.monotonic() >= self._hold_until:
            none = sorted(t for t, pub in pubs.items() if pub.get_subscription_count() == 0)
            self.get_logger().warn(f'starting after wait_for_subscribers '
                                   f'{self.settings.wait_for_subscribers_s:g} s with no node '
                                   'subscribed to every state topic'
                                   + (f' (none on {", ".join(none)})' if none else ''))
        else:
            return True
        self._hold_until = None
        return False

    def _on_tick(self) -> None:
        now = self._now()
        if now - self._tick_end < STALE_EVENT_S:      # queued while the last one ran
            return
        try:
            self._tick(now)
        finally:
            self._tick_end = self._now()

    def _tick(self, now: float) -> None:
        if self._paused or not self._active or self._stopped or self._held():
            self._pacer.start(now)
            if self._pub_clock is not None and now - self._still_clock >= 0.1:
                self._still_clock = now      # the time stands still, but it is there (10 Hz)
                self._pub_clock.publish(conv.clock_msg(self.sim_time_s))
            return
        # the ticks due (free running: as many as fit), within the pacer's wall budget
        self._pacer.run(now, lambda: self._run_tick(self._now()), self._now)

    def _run_tick(self, now: float) -> None:
        u = self._applied_voltages(now)
        if self._saturated_now and u is self._cmd:
            self._saturated_ticks += 1
        try:
            self._state = self._sim.advance(self._dt, self._substeps, u)
        except SimulationError as exc:
            self._sim_errors += 1
            self._count_refusal(str(exc))
            self.get_logger().error(f'simulation step failed, state kept: {exc}',
                                    throttle_duration_sec=1.0)
            return
        self._t_model = float(self._sim.time_s)
        why = implausible(self._state, self._limits)
        if why:                      # no motion of this motor: stop, never publish it
            self._stopped = why
            self._sim_errors += 1
            self.get_logger().error(f'physics stopped at t = {self.sim_time_s:.3f} s: {why}; '
                                    '~/reset restarts from the initial state')
            return
        self._rate_steps.count += self._substeps
        self._rate_ticks.count += 1
        self._sim_total += self._tick_s
        self._publish_state(now)

    def _stamp(self) -> Any:
        if self._wall_driven:
            return self.get_clock().now().to_msg()
        return conv.time_msg(self.sim_time_s)

    def _publish_state(self, now: float) -> None:
        st = self._state
        stamp = self._stamp()
        try:
            js = conv.rotor_joint_state(st, stamp, self._joint)
            arrays = conv.state_arrays(st, self._n)
            act = conv.actuator_joint_state(st, self._names, stamp)
            reading = self._encoder.read(st.rotor_angle_rad, self.sim_time_s)
            enc = None if reading is None else conv.encoder_joint_state(
                *reading, stamp, self._joint)           # (None: fault.encoder_dropout)
        except (ValueError, ModelError) as exc:
            self._sim_errors += 1
            self.get_logger().error(f'state not published: {exc}',
                                    throttle_duration_sec=1.0)
            return
        if self._pub_clock is not None:
            self._pub_clock.publish(conv.clock_msg(self.sim_time_s))
        self._pub_js.publish(js)
        for topic, msg in arrays.items():
            self._pub_arr[topic].publish(msg)
        self._pub_act.publish(act)
        if enc is not None:
            self._pub_enc.publish(enc)
        if now - self._last_vis >= self._vis_period:
            self._last_vis = now
            self._publish_markers(stamp)
        if self._live is not None:
            self._publish_live(now, st, stamp)

    def _publish_live(self, now: float, st: Any, stamp: Any) -> None:
        try:
            self._live.publish(now, st, self._sim, self._names, conv.time_to_s(stamp),
                               self._joint)
        except Exception as exc:  # never let a viewer aid stop the physics
            self.get_logger().error(f'live view not sent: {exc}', throttle_duration_sec=5.0)

    def _publish_markers(self, stamp: Any) -> None:
        try:
            msg = self._markers.message(self._sim, stamp)
        except Exception as exc:  # never let a viewer aid stop the physics
            self.get_logger().error(f'markers not published: {exc}',
                                    throttle_duration_sec=5.0)
            return
        self._pub_vis.publish(msg)

    # ------------------------------------------------------------------ diagnostics
    def _other_clock_publishers(self) -> list[str]:
        """Return the other nodes publishing /clock while this one does (two time bases).

        Logged once each: a use_sim_time node would follow both clocks, back and forth.
        """
        if self._pub_clock is None:
            return []
        me = self.get_fully_qualified_name()
        others = sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                         for i in self.get_publishers_info_by_topic('/clock')} - {me})
        for name in set(others) - self._clock_rivals_logged:
            self.get_logger().warn(
                f'{name} also publishes /clock: use_sim_time nodes see two time bases; '
                'run one motor at real_time_factor != 1 per ROS graph (or domain)')
        self._clock_rivals_logged.update(others)
        return others

    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        now = self._now()
        ticks_hz = self._rate_ticks.read(now)
        steps_hz = self._rate_steps.read(now)
        self._rate_sim.count = self._sim_total
        rtf = self._rate_sim.read(now)
        u = self._applied_voltages(now)
        n_rej = sum(self._rejected.values())
        contact = self._sim.contact_stats
        compression = self._sim.peak_compression_n / self._sim.euler_load_n
        target = self._rtf
        with_load, back_driven = self._back_drive.driven(
            self.sim_time_s, self._state.rotor_angle_rad, self.settings.load_torque_nm,
            self._sim.config.stage_angle_rad)
        values = {
            'model_config': self._sim.config.name,
            'sim_time_s': self.sim_time_s,
            'physics_rate_hz': steps_hz,
            'publish_rate_hz': ticks_hz,
            'real_time_factor_target': target,
            'real_time_factor_achieved': rtf,
            # (judged only where a diagnostics second holds a few ticks: at 1e-6 a tick
            # comes every few hours, and its absence from one second says nothing)
            'real_time_factor_measurable': target * 1.0 / self._tick_s >= 5.0,
            'late_ticks': self._pacer.late_ticks,
            'overruns': self._pacer.overruns,
            'paused': self._paused,
            'commands_received': self._n_cmd,
            'command_age_s': self._watchdog.age_s(now),
            'watchdog': self._watchdog.state,
            'watchdog_trips': self._watchdog.trips,
            'watchdog_trip_age_s': self._watchdog.trip_age_s,
            'command_timeout_s': self.settings.command_timeout_s,
            'voltage_saturated': bool(self._saturated_now and u is self._cmd),
            'saturated_ticks': self._saturated_ticks,
            'applied_voltages_v': ' '.join(f'{x:.4g}' for x in u),
            'commands_rejected': n_rej,
            'last_rejection': self._last_rejection,
            'parameters_refused': self._refused_params,
            'simulation_errors': self._sim_errors,
            'load_torque_nm': self.settings.load_torque_nm,
            'rotation_with_load_rad': with_load,
            'back_driven': back_driven,
            'penetration_m': self._sim.penetration_m,
            'deepest_penetration_m': self._sim.deepest_penetration_m,
            'peak_compression_euler_ratio': compression,
            'peak_stretch_m': self._sim.peak_stretch_m,
            'peak_surface_strain': self._sim.peak_surface_strain,
            'surface_strain_limit': self._sim.surface_strain_limit,
            'peak_turn_rad': self._sim.peak_turn_rad,
            'contacts_in_force': contact['active_contacts'],
            'contact_solver_failures': contact['solver_failures'],
            'other_clock_publishers': ' '.join(self._other_clock_publishers()),
            'physics_stopped': self._stopped,
            'faults_injected': self._faults_text,
            'hydration': ' '.join(f'{x:.4g}' for x in self._sim.hydration),
            'commands_in_flight': self._delay.in_flight,
        }
        for kind, cnt in sorted(self._rejected.items()):
            values[f'rejected_{kind}'] = cnt
        level, message = sim_health(values, penetration_limit_m=PENETRATION_LIMIT_M)
        status = conv.diagnostic_status(
            f'{self.get_fully_qualified_name()}: motor simulation', level, message,
            f'ipmc_motor_sim:{self.get_fully_qualified_name()}', values)
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self._stamp()
        self._pub_diag.publish(arr)

    # ------------------------------------------------------------------ services
    def _on_reset(self, request: Any, response: Any) -> Any:
        before = self._t_model
        self._sim.reset()
        self._t_model = float(self._sim.time_s)
        self._t_offset += before - self._t_model   # the node's clock never goes back
        self._state = self._sim.state
        self._stopped = ''
        self._apply_settings(self.settings)
        self._encoder.reset()            # a fresh encoder (a frozen one reads anew)
        response.success = True
        response.message = f'motor reset to its initial state at t = {self.sim_time_s:.3f} s'
        self.get_logger().info(response.message)
        return response

    def set_paused(self, paused: bool) -> None:
        """Pause (True) or resume the physics (~/pause and the live view's switch)."""
        self._paused = bool(paused)
        if not self._paused:
            self._pacer.start(self._now())   # no catching up on the time paused

    def _on_pause(self, request: Any, response: Any) -> Any:
        self.set_paused(request.data)
        response.success = True
        response.message = 'paused' if self._paused else 'running'
        return response

    # ------------------------------------------------------------------ parameters
    def _changed(self, params: list[Any]) -> tuple[SimSettings | None, dict[str, Any], str]:
        """Return the settings and per-actuator faults with ``params``, or why refused."""
        new, reason = settings_change(self.settings, params)
        faults = dict(self._actuator_faults)
        if new is None:
            return None, faults, reason
        merged, reason = check_changes(self._spec_by_name, faults,
                                       [p for p in params if p.name in faults], fault_check)
        return (None if reason else new), {k: merged[k] for k in faults}, reason

    def _on_set_parameters(self, params: list[Any]) -> Any:
        new, _, reason = self._changed(params)
        self._pending_sim = None
        if new is not None and new.model_config != self.settings.model_config:
            loaded = self._try_load(new.model_config)
            sim = None if isinstance(loaded, str) else loaded[0]
            if sim is None:
                reason = loaded
            elif sim.n_actuators != self._n:
                reason = (f'model_config {new.model_config!r} has {sim.n_actuators} '
                          f'actuators, the node {self._n} (actuator_names is read-only)')
            else:
                self._pending_sim = sim
        if new is not None and not reason:
            reason = model_check(new, (self._pending_sim or self._sim).config)
        # (a refusal is counted and logged by RefusalCounting, with rclpy's own)
        return SetParametersResult(successful=not reason, reason=reason)

    def _on_parameter_refused(self, reason: str) -> None:
        # (may run inside declare_all, before the counters exist)
        self._refused_params = getattr(self, '_refused_params', 0) + 1
        if hasattr(self, '_errors'):
            self._count_refusal(reason)
        self.get_logger().warn(f'parameter change refused: {reason}',
                               throttle_duration_sec=1.0)

    def _after_set_parameters(self, params: list[Any]) -> None:
        new, self._actuator_faults, _ = self._changed(params)
        assert new is not None          # (checked by _on_set_parameters before rclpy set it)
        if self._pending_sim is not None:
            self._install_model(self._pending_sim)
            self._pending_sim = None
            self._publish_description()
            self._describe_load_range(self._sim.config)
            self.get_logger().info(f'model reloaded: {self._sim.config.name!r}')
        old = self.settings
        timing = (new.physics_rate_hz, new.publish_rate_hz, new.real_time_factor) != (
            old.physics_rate_hz, old.publish_rate_hz, old.real_time_factor)
        self._apply_settings(new)
        self._advertise_clock()
        if timing:
            self._restart_timer()
        self.get_logger().info('parameters set: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in params))

    def parameter_value(self, name: str) -> Any:
        """Return the value in force of parameter ``name`` (a field or an actuator fault)."""
        if name in self._actuator_faults:
            return self._actuator_faults[name]
        return self.settings.params()[name]


#: The live view's pause switch (as ~/pause).
PAUSED = ParamSpec('paused', 'bool', 'true: the physics paused (as ~/pause)')


def live_controls(node: SimNode, driver: Any = None) -> Any:
    """Return the live view's controls of ``node``: its parameters, its pause, the drive.

    A change of the node's parameters goes through its own ``set_parameters_atomically``
    (the descriptors' ranges and the node's checks, as ``ros2 param set``; several at once
    all or none); read-only parameters are shown, not set. ``driver`` (a
    :class:`.ros.live_drive.DriverLink`) adds ``amplitude``, ``period`` and ``enabled``,
    forwarded to driver_node and checked there.
    """
    from rclpy.parameter import Parameter

    from ..live.controls import AMPLITUDE, ENABLED, PERIOD, Control, Controls, constant_controls
    from ..ros.live_drive import DRIVE_NAMES

    def batch(values: dict[str, Any]) -> list[str]:
        # all or none where it can be: a drive change with no driver up refuses the whole
        # request, the node's parameters go together (set_parameters_atomically), and only
        # then the pause and the drive (whose refusal comes later, from driver_node)
        drive = {k: values.pop(k) for k in DRIVE_NAMES if k in values}
        paused = values.pop('paused', None)
        refusals = [why for k, v in drive.items()
                    if (why := driver.ready(k) or driver.check(k, v))]
        if refusals:
            return refusals
        if values:
            try:
                params = [Parameter(k, value=v) for k, v in values.items()]
            except (TypeError, ValueError) as exc:
                return [f'not a parameter value: {exc}']
            result = node.set_parameters_atomically(params)
            if not result.successful:
                return [result.reason or 'refused']
        if paused is not None:
            node.set_paused(paused)
        return [why for k, v in drive.items() if (why := driver.set(k, v))]

    table = [Control(spec, (lambda n=name: node.parameter_value(n)),
                     None if spec.read_only else (lambda v: ''))
             for name, spec in node._spec_by_name.items()]
    table.append(Control(PAUSED, lambda: node._paused, lambda v: ''))
    table += constant_controls(lambda: node._sim.config)
    if driver is not None:
        table += [Control(spec, (lambda n=spec.name: driver.values()[n]), lambda v: '')
                  for spec in (AMPLITUDE, PERIOD, ENABLED)]
    return Controls(table, batch=batch)


def usage() -> str:
    """Return the ``--help`` text."""
    per_actuator = '\n'.join(
        f'  fault.<actuator>.{leaf} ({kw["kind"]}, default {getattr(HEALTHY, attr)!r}): '
        f'{kw["description"]}' for leaf, attr, kw in fp.ACTUATOR_FAULTS)
    return (node_usage(NODE_NAME, __doc__, SPECS, TOPICS, SERVICES)
            + '\nPer-actuator faults (<actuator>: an actuator_names entry, e.g. '
            'fault.ipmc_2.open_circuit; changeable at run time; docs/faults.md):\n'
            + per_actuator + '\n')


def main(args: list[str] | None = None) -> int:
    """Console script entry: ``sim_node [--help] [--ros-args ...]``."""
    return run_main(args, usage, SimNode, events_executor=True)


if __name__ == '__main__':
    sys.exit(main())
