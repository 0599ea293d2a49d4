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
from typing import TYPE_CHECKING, Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from ..model.limits import PENETRATION_LIMIT_M
from ..ros import conversions as conv
from ..ros import fault_params as fp
from ..ros import sim_model as sm
from ..ros.health import sim_health
from ..ros.interfaces import SIM_SERVICES, SIM_TOPICS
from ..ros.lifecycle import ManagedNode
from ..ros.pacing import DIAGNOSTICS_PERIOD_S, STALE_EVENT_S, Pacer
from ..ros.params import RefusalCounting, StartupError, declare_all, narrow_range, try_config
from ..ros.qos import RELIABLE_10
from ..ros.runtime import node_usage, run_main
from ..ros.sim_clock import SimClock
from ..ros.sim_commands import Commands
from ..ros.sim_diagnostics import sim_values
from ..ros.sim_inputs import SimInputs
from ..ros.sim_run import SimRun
from ..ros.sim_topics import StateTopics
from ..ros.sim_views import ModelViews
from ..ros.start_hold import StartHold
from ..settings.sim import SimSettings

if TYPE_CHECKING:      # (the simulator's kernels load with the model, after the checks)
    from ..model.motor import MotorSimulator

NODE_NAME = 'sim_node'
#: The parameters: the fields of SimSettings (settings/sim.py), then per actuator its
#: faults (ros/fault_params.py), named by actuator_names.
SPECS = SimSettings.specs()


class SimNode(RefusalCounting, ManagedNode):
    """The simulated motor: physics in substeps of the publish tick, state topics.

    ``autostart=True`` (sim_node): configured and active once constructed; False
    (sim_lifecycle_node): a lifecycle node, unconfigured (ros/lifecycle.py). Read by the
    live view (ros/sim_live.py): ``settings``, ``simulator``, ``actuator_names``,
    ``joint_name``, ``views``, ``steady_clock``, ``parameter_specs``, ``paused``.
    """

    def __init__(self, *, autostart: bool = True, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, autostart=autostart, **kwargs)

    def _build(self) -> None:
        """Declare the parameters, load the model, create the topics, services and timers."""
        self.steady_clock = Clock(clock_type=ClockType.STEADY_TIME)
        shipped = SimSettings.shipped_defaults()
        decl = declare_all(
            self, SimSettings, shipped, fp.fault_check, model_check=sm.model_check,
            load_config=try_config, more_prefix=fp.PREFIX,
            more_specs=lambda values, config: fp.actuator_fault_table(sm.resolve_names(
                values['actuator_names'], shipped['actuator_names'], config)))
        self.settings: SimSettings = decl.settings
        sim = sm.build(self.settings.model_config, decl.config, True,
                       self.context.try_shutdown)
        if isinstance(sim, str):
            raise StartupError(sim)
        sm.compile_kernels(sim, self.get_logger(), self.context.try_shutdown)
        self._run = SimRun(sim, time.monotonic(), self.refused_early)
        self.refusals = self._run.count
        self.actuator_names = sm.resolve_names(self.settings.actuator_names,
                                            shipped['actuator_names'], decl.config,
                                            self.get_logger())
        self.parameter_specs = {s.name: s for s in decl.specs}
        #: the per-actuator faults (fault.<actuator>.<leaf>), by parameter name
        fields = self.settings.params()
        self._actuator_faults = {k: v for k, v in decl.values.items() if k not in fields}
        self._describe_load_range(decl.config)
        self.joint_name = self.settings.joint_prefix + conv.ROTOR_JOINT
        self._inputs = SimInputs(self._run.n)
        self._commands = Commands(self._run.n, self._inputs, self._run.count)
        self.paused = self.settings.start_paused
        self._sim_clock = SimClock(self)
        self.views = ModelViews(self, self.settings.publish_robot_description)
        self._apply_settings(self.settings)
        self._topics = StateTopics(self)
        self.views.describe(decl.config, self.settings.joint_prefix)
        self._pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', RELIABLE_10)
        self.create_subscription(Float64MultiArray, 'phase_voltages', self._on_voltages,
                                 RELIABLE_10)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.create_service(SetBool, '~/pause', self._on_pause)
        self._hold = StartHold(self.settings.wait_for_subscribers_s)   # (armed: set_active)
        self._tick_end = -math.inf
        self._timer: Any = None
        self._restart_timer()
        self.create_timer(DIAGNOSTICS_PERIOD_S, self._publish_diagnostics,
                          clock=self.steady_clock)
        self._change: sm.Change | None = None
        self._live: Any = None
        if self.settings.live:
            from ..ros.sim_live import SimLive
            self._live = SimLive(self)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        s = self.settings
        self.get_logger().info(
            f'model {decl.config.name!r}, {self._run.n} actuators, physics '
            f'{s.physics_rate_hz:g} Hz, publish {s.publish_rate_hz:g} Hz, '
            f'real_time_factor {s.real_time_factor:g}')

    def _apply_settings(self, s: SimSettings) -> None:
        self.settings = s
        self._substeps = s.substeps
        self._tick_s = 1.0 / s.publish_rate_hz
        self._dt = self._tick_s / self._substeps
        self._commands.watchdog.set_timeout(s.command_timeout_s)
        self.views.apply(s)
        self._run.apply(s)
        self._log(*self._inputs.apply(s, self._run.sim, self._actuator_faults,
                                      self.actuator_names))

    def _log(self, level: str, line: str) -> None:
        if level == 'warn':
            self.get_logger().warn(line)
        elif level == 'info':
            self.get_logger().info(line)

    def _describe_load_range(self, config: Any) -> None:
        """Give load_torque the range of ``config``: +- its blocking torque."""
        limit, words = sm.load_torque_range(config)
        narrow_range(self, SimSettings.field_of('load_torque').spec, -limit, limit, words)

    def _restart_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._pacer = Pacer(self._tick_s, self.settings.real_time_factor)
        self._timer = self.create_timer(self._pacer.timer_period_s, self._on_tick,
                                        clock=self.steady_clock)
        self._pacer.start(time.monotonic())

    def _teardown(self) -> None:
        """Stop the live view and drop the model (cleanup)."""
        self.stop_live()
        self._run = self._change = self.views = self.refusals = None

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
        return self._run.sim

    @property
    def substeps(self) -> int:
        """Return the physics steps per publish tick."""
        return self._substeps

    @property
    def ticks_published(self) -> int:
        """Return how many state ticks the node has published."""
        return self._run.ticks.count

    @property
    def commands_rejected(self) -> int:
        """Return how many phase_voltages commands were refused so far."""
        return sum(self._run.count.rejected.values())

    @property
    def sim_time_s(self) -> float:
        """Return the node's simulated time (monotonic across resets and reloads)."""
        return self._run.sim_time_s

    # ------------------------------------------------------------------ hot path
    def _on_voltages(self, msg: Any) -> None:
        refused = self._commands.receive(msg, self.settings, time.monotonic(), self.sim_time_s)
        if refused:
            self.get_logger().warn(refused, throttle_duration_sec=1.0)

    def _applied_voltages(self, now: float) -> np.ndarray:
        volts, tripped = self._commands.applied(now, self.sim_time_s,
                                                self.settings.command_timeout_s)
        if tripped:
            self.get_logger().warn(tripped)
        return volts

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
        held, level, line = self._hold.judge(
            time.monotonic(), self._topics.readers(self._sim_clock.publisher))
        self._log(level, line)
        return held

    def _on_tick(self) -> None:
        now = time.monotonic()
        if now - self._tick_end < STALE_EVENT_S:      # queued while the last one ran
            return
        try:
            if self.paused or not self._active or self._run.stopped or self._held():
                self._pacer.start(now)
                self._sim_clock.standing_still(now, self.sim_time_s)
                return
            # the ticks due (free running: as many as fit), within the pacer's wall budget
            self._pacer.run(now, lambda: self._run_tick(time.monotonic()), time.monotonic)
        finally:
            self._tick_end = time.monotonic()

    def _run_tick(self, now: float) -> None:
        u = self._applied_voltages(now)
        c = self._run.count
        c.saturated_ticks += int(c.saturated_now and self._commands.commanded(u))
        failed = self._run.step(self._dt, self._substeps, u, self._tick_s)
        if failed:
            self.get_logger().error(failed, throttle_duration_sec=1.0)
        else:
            self._publish_state(now)

    def _publish_state(self, now: float) -> None:
        st, t = self._run.state, self.sim_time_s
        stamp = self._sim_clock.stamp(t)
        failed = self._topics.publish(st, stamp, self.joint_name, self.actuator_names,
                                      self._inputs.encoder.read(st.rotor_angle_rad, t),
                                      self._sim_clock, t)
        if failed:
            self._run.count.simulation_errors += 1
            self.get_logger().error(failed, throttle_duration_sec=1.0)
            return
        self.views.publish(now, self._run.sim, stamp)
        if self._live is not None:
            self._live.publish(now, st, stamp)

    def _publish_diagnostics(self) -> None:
        if not self._active:
            return
        now = time.monotonic()
        applied = self._applied_voltages(now)
        values = sim_values(self._run, self.settings, now, applied,
                            commanded=self._commands.commanded(applied),
                            pacer=self._pacer, paused=self.paused,
                            watchdog=self._commands.watchdog,
                            rivals=self._sim_clock.rivals(), inputs=self._inputs)
        level, message = sim_health(values, penetration_limit_m=PENETRATION_LIMIT_M)
        self._pub_diag.publish(conv.diagnostic_array(
            self.get_fully_qualified_name(), 'motor simulation', 'ipmc_motor_sim', level,
            message, values, self._sim_clock.stamp(self.sim_time_s)))

    # ------------------------------------------------------------------ services
    def _on_reset(self, request: Any, response: Any) -> Any:
        response.message = self._run.reset(self.settings)
        self._apply_settings(self.settings)
        self._inputs.encoder.reset()            # a fresh encoder (a frozen one reads anew)
        response.success = True
        self.get_logger().info(response.message)
        return response

    def set_paused(self, paused: bool) -> None:
        """Pause (True) or resume the physics (~/pause and the live view's switch)."""
        self.paused = bool(paused)
        if not self.paused:
            self._pacer.start(time.monotonic())   # no catching up on the time paused

    def _on_pause(self, request: Any, response: Any) -> Any:
        self.set_paused(request.data)
        response.success = True
        response.message = 'paused' if self.paused else 'running'
        return response

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, params: list[Any]) -> Any:
        self._change = sm.judge_change(self.settings, self._actuator_faults,
                                    self.parameter_specs, params, self._run.sim)
        # (a refusal is counted and logged by RefusalCounting, with rclpy's own)
        return SetParametersResult(successful=not self._change.reason,
                                   reason=self._change.reason)

    def _after_set_parameters(self, params: list[Any]) -> None:
        change, self._change = self._change, None
        assert change is not None and change.settings is not None   # (judged just before)
        new, self._actuator_faults = change.settings, change.faults
        if change.sim is not None:
            self._run.install(change.sim)
            self.views.describe(change.sim.config, self.settings.joint_prefix)
            self._describe_load_range(change.sim.config)
            self.get_logger().info(f'model reloaded: {change.sim.config.name!r}')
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
    return (node_usage(NODE_NAME, __doc__, SPECS, SIM_TOPICS, SIM_SERVICES)
            + fp.fault_help())


def main(args: list[str] | None = None) -> int:
    """Console script entry: ``sim_node [--help] [--ros-args ...]``."""
    return run_main(args, usage, SimNode, events_executor=True)


if __name__ == '__main__':
    sys.exit(main())
