"""sim_node's live view reaching the drive: driver_node's amplitude, period and enable.

The drive of a ROS run is driver_node's, not sim_node's: the live view changes it there,
with driver_node's own checks, as ``ros2 param set`` and the ``~/enable`` service would
(:class:`DriverLink`). Requests are asynchronous (never a wait in the executor): a
refusal reaches the client as a status message when the driver answers, a taken value
as the parameters' new values.
"""

from __future__ import annotations

from typing import Any, Callable

#: The drive values sim_node's live view forwards (driver_node parameters) and the switch.
FORWARDED = ('amplitude', 'period')
ENABLED = 'enabled'


class DriverLink:
    """Forward drive changes to driver node ``driver`` (a name relative to ``node``'s).

    ``values()`` are the driver's last known values (None until it answered);
    ``report(text)`` hears a refusal, ``changed()`` a value taken.
    """

    def __init__(self, node: Any, driver: str, report: Callable[[str], None],
                 changed: Callable[[], None]):
        from rclpy.parameter_client import AsyncParameterClient
        from std_srvs.srv import SetBool

        self.driver = driver
        self._node = node
        self._report = report
        self._changed = changed
        self._params = AsyncParameterClient(node, driver)
        self._enable = node.create_client(SetBool, f'{driver}/enable')
        self._known: dict[str, Any] = {name: None for name in (*FORWARDED, ENABLED)}
        self._asking = False

    def values(self) -> dict[str, Any]:
        """Return the driver's last known drive values (None: not known yet)."""
        return dict(self._known)

    def poll(self) -> None:
        """Ask the driver for its values while they are not known (from a timer)."""
        if (self._asking or all(self._known[n] is not None for n in FORWARDED)
                or not self._params.services_are_ready()):
            return
        self._asking = True
        self._params.get_parameters(list(FORWARDED)).add_done_callback(self._on_values)

    def _on_values(self, future: Any) -> None:
        from rclpy.parameter import parameter_value_to_python
        self._asking = False
        result = future.result()
        if result is None:
            return
        for name, value in zip(FORWARDED, result.values, strict=False):
            self._known[name] = parameter_value_to_python(value)
        self._changed()

    def set(self, name: str, value: Any) -> str:
        """Send one drive change; return '' when sent, else why it cannot be."""
        if name == ENABLED:
            from std_srvs.srv import SetBool
            if not self._enable.service_is_ready():
                return f'{ENABLED}: no {self.driver} (its ~/enable service is not up)'
            self._enable.call_async(SetBool.Request(data=bool(value))).add_done_callback(
                lambda f, v=bool(value): self._on_enabled(f, v))
            return ''
        if not self._params.services_are_ready():
            return f'{name}: no {self.driver} (its parameter services are not up)'
        from rclpy.parameter import Parameter
        self._params.set_parameters([Parameter(name, value=value)]).add_done_callback(
            lambda f, n=name, v=value: self._on_set(f, n, v))
        return ''

    def _on_set(self, future: Any, name: str, value: Any) -> None:
        response = future.result()
        result = None if response is None else response.results[0]
        if result is None or not result.successful:
            why = 'no answer' if result is None else (result.reason or 'refused')
            self._report(f'parameter refused by {self.driver}: {name}: {why}')
            return
        self._known[name] = value
        self._changed()

    def _on_enabled(self, future: Any, value: bool) -> None:
        response = future.result()
        if response is None or not response.success:
            why = 'no answer' if response is None else response.message
            self._report(f'{self.driver} ~/enable {value}: {why}')
            return
        self._known[ENABLED] = value
        self._changed()
