"""sim_node's live view: the Foxglove server over the node, its controls, the driver link.

:class:`SimLive` is what sim_node runs when ``live`` is true: a :class:`..live.server.
LiveServer` serving the state channels, the 3D scene and the controls of
:func:`live_controls` (the node's own parameters, its pause, and through a
:class:`.live_drive.DriverLink` the driver's amplitude, period and enable). A viewer's
failure is logged, never passed on to the physics. See docs/live.md.
"""

from __future__ import annotations

import time
from typing import Any

from ..settings.spec import ParamSpec
from . import conversions as conv
from .params import StartupError

#: The live view's pause switch (as ~/pause).
PAUSED = ParamSpec('paused', 'bool', 'true: the physics paused (as ~/pause)')
#: How often the server is served (s, steady clock): its sends and a client's requests.
SERVE_PERIOD_S = 0.05


class SimLive:
    """The live view of sim node ``node`` (StartupError when it cannot listen)."""

    def __init__(self, node: Any) -> None:
        from ..live import sdk_missing
        why = sdk_missing()
        if why:
            raise StartupError(f'parameters refused: live: {why}')
        from ..live.server import LiveError, LiveServer

        self._node = node
        self._log = node.get_logger()
        s = node.settings
        self.driver = None
        if s.live_driver:
            from .live_drive import DriverLink
            self.driver = DriverLink(node, s.live_driver, report=self._report,
                                     changed=self._changed)
        try:
            self.server: Any = LiveServer(
                live_controls(node, self.driver), host=s.live_host, port=s.live_port,
                name=node.get_fully_qualified_name(), frame_id=node.views.frame_id,
                log=self._say, namespace=node.get_namespace(), state_rate_hz=s.live_rate_hz,
                scene_rate_hz=s.live_scene_rate_hz)
        except LiveError as exc:
            raise StartupError(f'parameters refused: live: {exc}') from None
        node.create_timer(SERVE_PERIOD_S, self.serve, clock=node.steady_clock)
        self._log.info(f'live view on ws://{s.live_host}:{self.server.port} '
                       '(Foxglove: Open connection, Foxglove WebSocket)')

    @property
    def port(self) -> int:
        """Return the port the server listens on."""
        return int(self.server.port)

    def _say(self, level: str, text: str) -> None:
        # (one call site per severity: rclpy refuses two at one)
        if level == 'info':
            self._log.info(f'live view: {text}')
        elif level == 'warn':
            self._log.warn(f'live view: {text}', throttle_duration_sec=0.2)
        else:
            self._log.error(f'live view: {text}', throttle_duration_sec=0.2)

    def _report(self, text: str) -> None:
        if self.server is not None:
            self.server.report(text)

    def _changed(self) -> None:
        if self.server is not None:
            self.server.publish_values()

    def serve(self) -> None:
        """Serve the server (its sends, a client's requests); poll the driver's values."""
        if self.server is not None:
            self.server.serve()
        if self.driver is not None:
            self.driver.poll(time.monotonic())

    def publish(self, now: float, state: Any, stamp: Any) -> None:
        """Send the tick's state (throttled by the server to ``live_rate``)."""
        n = self._node
        try:
            self.server.publish(now, state, n.simulator, n.actuator_names, conv.time_to_s(stamp),
                               n.joint_name)
        except Exception as exc:  # never let a viewer aid stop the physics
            self._log.error(f'live view not sent: {exc}', throttle_duration_sec=5.0)

    def stop(self) -> None:
        """Stop the server (its port freed)."""
        if self.server is not None:
            self.server.stop()
            self.server = None


def live_controls(node: Any, driver: Any = None) -> Any:
    """Return the live view's controls of ``node``: its parameters, its pause, the drive.

    A change of the node's parameters goes through its own ``set_parameters_atomically``
    (the descriptors' ranges and the node's checks, as ``ros2 param set``; several at once
    all or none); read-only parameters are shown, not set. ``driver`` (a
    :class:`.live_drive.DriverLink`) adds ``amplitude``, ``period`` and ``enabled``,
    forwarded to driver_node and checked there.
    """
    from rclpy.parameter import Parameter

    from ..live.controls import AMPLITUDE, ENABLED, PERIOD, Control, Controls, constant_controls
    from .live_drive import DRIVE_NAMES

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
             for name, spec in node.parameter_specs.items()]
    table.append(Control(PAUSED, lambda: node.paused, lambda v: ''))
    table += constant_controls(lambda: node.simulator.config)
    if driver is not None:
        table += [Control(spec, (lambda n=spec.name: driver.values()[n]), lambda v: '')
                  for spec in (AMPLITUDE, PERIOD, ENABLED)]
    return Controls(table, batch=batch)
