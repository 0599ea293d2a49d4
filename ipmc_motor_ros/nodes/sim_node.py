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
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from ..model.errors import ModelError, SimulationError
from ..model.faults import HEALTHY
from ..model.motor import PENETRATION_LIMIT_M, MotorSimulator
from ..model.scales import BackDrive, implausible, load_torque_limit_nm, state_limits
from ..ros import conversions as conv
from ..ros import fault_params as fp
from ..ros.health import sim_health
from ..ros.lifecycle import ManagedNode
from ..ros.markers import MotorMarkers
from ..ros.pacing import DIAGNOSTICS_PERIOD_S, STALE_EVENT_S, Pacer, RateCounter
from ..ros.params import RefusalCounting, check_changes, declare_all, settings_change
from ..ros.qos import LATCHED, MARKERS, RELIABLE_10, STATE
from ..ros.runtime import node_usage, run_main
from ..ros.sim_clock import SimClock
from ..ros.sim_diagnostics import Counters, sim_values
from ..ros.sim_inputs import SimInputs
from ..ros.sim_model import compile_kernels, model_check, resolve_names, try_load
from ..ros.start_hold import StartHold
from ..ros.urdf import robot_description
from ..ros.watchdog import CommandWatchdog
from ..settings.sim import SimSettings

NODE_NAME = 'sim_node'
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
ARRAYS = ('actuator_currents', 'actuator_curvatures', 'actuator_voltages')


class SimNode(RefusalCounting, ManagedNode):
    """The simulated motor: physics in substeps of the publish tick, state topics.

    ``autostart=True`` (sim_node): configured and active once constructed; False
    (sim_lifecycle_node): a lifecycle node, unconfigured (ros/lifecycle.py).
    """

    def __init__(self, *, autostart: bool = True, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, autostart=autostart, **kwargs)

    def _build(self) -> None:
        """Declare the parameters, load the model, create the topics, services and timers."""
        self._markers: Any = None         # (a managed node configured again: all anew)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        shipped = SimSettings.shipped_defaults()
        decl = declare_all(
            self, SimSettings, shipped, fp.fault_check, model_check=model_check,
            load_model=lambda name: try_load(name, True, self.context.try_shutdown),
            more_prefix=fp.PREFIX, more_specs=lambda values, sim: fp.actuator_fault_table(
                resolve_names(values['actuator_names'], shipped['actuator_names'], sim)))
        sim = decl.model
        compile_kernels(sim, self.get_logger(), self.context.try_shutdown)
        self.settings: SimSettings = decl.settings
        self._count = Counters(parameters_refused=getattr(self, '_refused_early', 0))
        self._names = resolve_names(self.settings.actuator_names, shipped['actuator_names'],
                                    sim, self.get_logger())
        self._spec_by_name = {s.name: s for s in decl.specs}
        #: the per-actuator faults (fault.<actuator>.<leaf>), by parameter name
        fields = self.settings.params()
        self._actuator_faults = {k: v for k, v in decl.values.items() if k not in fields}
        self._describe_load_range(sim.config)
        self._joint = self.settings.joint_prefix + conv.ROTOR_JOINT
        self._install_model(sim)
        self._cmd = np.zeros(sim.n_actuators)    # (the hot path reads attributes only)
        self._inputs = SimInputs(sim.n_actuators)
        self._watchdog = CommandWatchdog(0.0)
        self._paused = self.settings.start_paused
        self._sim_clock = SimClock(self)
        self._apply_settings(self.settings)
        self._pub_js = self.create_publisher(JointState, 'joint_states', STATE)
        self._pub_arr = {t: self.create_publisher(Float64MultiArray, t, STATE) for t in ARRAYS}
        self._pub_act = self.create_publisher(JointState, 'actuator_states', STATE)
        self._pub_enc = self.create_publisher(JointState, 'encoder', STATE)
        self._pub_vis = self.create_publisher(MarkerArray, 'visualization', MARKERS)
        self._pub_desc = (self.create_publisher(String, 'robot_description', LATCHED)
                          if self.settings.publish_robot_description else None)
        self._publish_description()
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE_10)
        self.create_subscription(Float64MultiArray, 'phase_voltages', self._on_voltages,
                                 RELIABLE_10)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)
        self._hold = StartHold(self.settings.wait_for_subscribers_s)   # (armed: set_active)
        now = time.monotonic()
        self._rate_ticks, self._rate_steps, self._rate_sim = (RateCounter(now) for _ in 'tsr')
        self._sim_total = 0.0
        self._tick_end = self._last_vis = -math.inf
        self._timer: Any = None
        self._restart_timer()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics, clock=self._steady)
        self._pending_sim: Any = None
        self._live: Any = None
        if self.settings.live:
            from ..ros.sim_live import SimLive
            self._live = SimLive(self)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        s = self.settings
        self.get_logger().info(
            f'model {sim.config.name!r}, {sim.n_actuators} actuators, physics '
            f'{s.physics_rate_hz:g} Hz, publish {s.publish_rate_hz:g} Hz, '
            f'real_time_factor {s.real_time_factor:g}')

    # ------------------------------------------------------------------ the model
    def _install_model(self, sim: MotorSimulator) -> None:
        self._sim = sim
        self._n = sim.n_actuators
        self._state = sim.state
        self._t_offset = getattr(self, '_t_offset', 0.0) + getattr(self, '_t_model', 0.0)
        self._t_model = 0.0
        self._stopped = ''               # why the physics stopped (an implausible state)

    def _apply_settings(self, s: SimSettings) -> None:
        self.settings = s
        self._substeps = s.substeps
        self._tick_s = 1.0 / s.publish_rate_hz
        self._dt = self._tick_s / self._substeps
        self._watchdog.set_timeout(s.command_timeout_s)
        self._vis_period = (1.0 / s.visualization_rate_hz if s.visualization_rate_hz > 0
                            else math.inf)
        if self._markers is None or self._markers.full_mesh != s.visualization_full_mesh:
            self._markers = MotorMarkers(s.visualization_full_mesh,
                                         s.frame_id or f'{s.joint_prefix}motor')
        self._sim.load_torque_nm = s.load_torque_nm
        self._limits = state_limits(self._sim.config, s.load_torque_nm, s.max_voltage_v)
        self._back_drive = BackDrive()   # a new load or a reset: a new history
        level, line = self._inputs.apply(s, self._sim, self._actuator_faults, self._names)
        if level == 'warn':
            self.get_logger().warn(line)
        elif level == 'info':
            self.get_logger().info(line)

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
        """Publish the model's URDF (joint_prefix on its names; its joint: rotor_joint)."""
        if self._pub_desc is not None:
            self._pub_desc.publish(String(data=robot_description(
                self._sim.config, prefix=self.settings.joint_prefix)))

    def _restart_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._pacer = Pacer(self._tick_s, self.settings.real_time_factor)
        self._timer = self.create_timer(self._pacer.timer_period_s, self._on_tick,
                                        clock=self._steady)
        self._pacer.start(time.monotonic())

    def _teardown(self) -> None:
        """Stop the live view and drop the model (cleanup)."""
        self.stop_live()
        self._sim = self._pending_sim = self._markers = None

    def stop_live(self) -> None:
        """Stop the live view's server, if it runs (at shutdown and cleanup)."""
        if getattr(self, '_live', None) is not None:
            self._live.stop()
            self._live = None

    def destroy_node(self) -> None:
        """Stop the live view, then destroy the node."""
        self.stop_live()
        super().destroy_node()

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
        return sum(self._count.rejected.values())

    @property
    def sim_time_s(self) -> float:
        """Return the node's simulated time (monotonic across resets and reloads)."""
        return self._t_offset + self._t_model

    # ------------------------------------------------------------------ hot path
    def _on_voltages(self, msg: Any) -> None:
        s, c = self.settings, self._count
        chk = conv.voltages_from_msg(msg, self._n, s.reject_voltage_v)
        if not chk.ok:
            c.reject(chk.kind, chk.reason)
            self.get_logger().warn(f'command refused, keeping the last good one: '
                                   f'{chk.reason}', throttle_duration_sec=1.0)
            return
        cmd, c.saturated_now = conv.clamp_voltages(chk.value, s.max_voltage_v)
        self._inputs.delay.send(self.sim_time_s, cmd)
        self._watchdog.command(time.monotonic(), self.sim_time_s)
        c.commands += 1

    def _applied_voltages(self, now: float) -> np.ndarray:
        self._cmd = self._inputs.delay.at(self.sim_time_s)     # (fault.command_delay: a late one)
        apply, tripped = self._watchdog.check(now, self.sim_time_s)
        if tripped:
            self.get_logger().warn(
                f'watchdog: no valid phase_voltages for {self._watchdog.age_s(now):.3f} s '
                f'(command_timeout {self.settings.command_timeout_s:g} s); applying 0 V')
        return self._cmd if apply else np.zeros(self._n)

    def set_active(self, active: bool) -> None:
        """Run physics and publish (True), or neither (False: a managed node inactive)."""
        self._active = bool(active)
        if self._active:
            self._hold.arm(time.monotonic())
        self._pacer.start(time.monotonic())  # no catching up on the time spent inactive
        self._sim_clock.advertise(self.settings.real_time_factor == 1.0, self._active)

    def _held(self) -> bool:
        """Whether the start is still held for a recorder (wait_for_subscribers)."""
        if self._hold.until is None:
            return False
        pubs = {'joint_states': self._pub_js, 'actuator_states': self._pub_act,
                'encoder': self._pub_enc, **self._pub_arr}
        if self._sim_clock.publisher is not None:
            pubs['/clock'] = self._sim_clock.publisher
        graph = {}
        for topic, pub in pubs.items():
            info = self.get_subscriptions_info_by_topic(pub.topic_name)
            graph[topic] = ({f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in info},
                            pub.get_subscription_count() >= len(info))
        held, level, line = self._hold.judge(time.monotonic(), graph)
        if level == 'info':
            self.get_logger().info(line)
        elif level == 'warn':
            self.get_logger().warn(line)
        return held

    def _on_tick(self) -> None:
        now = time.monotonic()
        if now - self._tick_end < STALE_EVENT_S:      # queued while the last one ran
            return
        try:
            if self._paused or not self._active or self._stopped or self._held():
                self._pacer.start(now)
                self._sim_clock.standing_still(now, self.sim_time_s)
                return
            # the ticks due (free running: as many as fit), within the pacer's wall budget
            self._pacer.run(now, lambda: self._run_tick(time.monotonic()), time.monotonic)
        finally:
            self._tick_end = time.monotonic()

    def _run_tick(self, now: float) -> None:
        u = self._applied_voltages(now)
        c = self._count
        c.saturated_ticks += int(c.saturated_now and u is self._cmd)
        try:
            self._state = self._sim.advance(self._dt, self._substeps, u)
        except SimulationError as exc:
            c.simulation_errors += 1
            c.error(str(exc))
            self.get_logger().error(f'simulation step failed, state kept: {exc}',
                                    throttle_duration_sec=1.0)
            return
        self._t_model = float(self._sim.time_s)
        why = implausible(self._state, self._limits)
        if why:                      # no motion of this motor: stop, never publish it
            self._stopped = why
            c.simulation_errors += 1
            self.get_logger().error(f'physics stopped at t = {self.sim_time_s:.3f} s: {why}; '
                                    '~/reset restarts from the initial state')
            return
        self._rate_steps.count += self._substeps
        self._rate_ticks.count += 1
        self._sim_total += self._tick_s
        self._publish_state(now)

    def _publish_state(self, now: float) -> None:
        st = self._state
        stamp = self._sim_clock.stamp(self.sim_time_s)
        try:
            js = conv.rotor_joint_state(st, stamp, self._joint)
            arrays = conv.state_arrays(st, self._n)
            act = conv.actuator_joint_state(st, self._names, stamp)
            reading = self._inputs.encoder.read(st.rotor_angle_rad, self.sim_time_s)
            enc = None if reading is None else conv.encoder_joint_state(
                *reading, stamp, self._joint)           # (None: fault.encoder_dropout)
        except (ValueError, ModelError) as exc:
            self._count.simulation_errors += 1
            self.get_logger().error(f'state not published: {exc}',
                                    throttle_duration_sec=1.0)
            return
        self._sim_clock.tick(self.sim_time_s)
        self._pub_js.publish(js)
        for topic, msg in arrays.items():
            self._pub_arr[topic].publish(msg)
        self._pub_act.publish(act)
        if enc is not None:
            self._pub_enc.publish(enc)
        if now - self._last_vis >= self._vis_period:
            self._last_vis = now
            try:
                self._pub_vis.publish(self._markers.message(self._sim, stamp))
            except Exception as exc:  # never let a viewer aid stop the physics
                self.get_logger().error(f'markers not published: {exc}',
                                        throttle_duration_sec=5.0)
        if self._live is not None:
            self._live.publish(now, st, stamp)

    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        now = time.monotonic()
        values = sim_values(self, now, self._applied_voltages(now))
        level, message = sim_health(values, penetration_limit_m=PENETRATION_LIMIT_M)
        name = self.get_fully_qualified_name()
        status = conv.diagnostic_status(f'{name}: motor simulation', level, message,
                                        f'ipmc_motor_sim:{name}', values)
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = self._sim_clock.stamp(self.sim_time_s)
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
        self._inputs.encoder.reset()            # a fresh encoder (a frozen one reads anew)
        response.success = True
        response.message = f'motor reset to its initial state at t = {self.sim_time_s:.3f} s'
        self.get_logger().info(response.message)
        return response

    def set_paused(self, paused: bool) -> None:
        """Pause (True) or resume the physics (~/pause and the live view's switch)."""
        self._paused = bool(paused)
        if not self._paused:
            self._pacer.start(time.monotonic())   # no catching up on the time paused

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
                                       [p for p in params if p.name in faults], fp.fault_check)
        return (None if reason else new), {k: merged[k] for k in faults}, reason

    def _on_set_parameters(self, params: list[Any]) -> Any:
        new, _, reason = self._changed(params)
        self._pending_sim = None
        if new is not None and new.model_config != self.settings.model_config:
            loaded = try_load(new.model_config)
            if isinstance(loaded, str):
                reason = loaded
            elif loaded[0].n_actuators != self._n:
                reason = (f'model_config {new.model_config!r} has {loaded[0].n_actuators} '
                          f'actuators, the node {self._n} (actuator_names is read-only)')
            else:
                self._pending_sim = loaded[0]
        if new is not None and not reason:
            reason = model_check(new, (self._pending_sim or self._sim).config)
        # (a refusal is counted and logged by RefusalCounting, with rclpy's own)
        return SetParametersResult(successful=not reason, reason=reason)

    def _on_parameter_refused(self, reason: str) -> None:
        if hasattr(self, '_count'):
            self._count.parameters_refused += 1
            self._count.error(reason)
        else:                           # (inside declare_all, before the counters exist)
            self._refused_early = getattr(self, '_refused_early', 0) + 1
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
        self._sim_clock.advertise(new.real_time_factor == 1.0, self._active)
        if timing:
            self._restart_timer()
        self.get_logger().info('parameters set: ' + ', '.join(
            f'{p.name}={p.value!r}' for p in params))

    def parameter_value(self, name: str) -> Any:
        """Return the value in force of parameter ``name`` (a field or an actuator fault)."""
        if name in self._actuator_faults:
            return self._actuator_faults[name]
        return self.settings.params()[name]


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
