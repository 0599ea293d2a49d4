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
DRIVE_NAMES = (*FORWARDED, ENABLED)
#: The driver's limits read with them, for the checks made before any of a request is
#: taken (a request is all or none: a value the driver would refuse refuses all of it).
LIMITS = ('max_voltage',)
#: How often the driver's values are read again (s): a change made elsewhere shows.
REREAD_S = 1.0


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
        self._known: dict[str, Any] = {name: None for name in DRIVE_NAMES}
        self._limits: dict[str, Any] = {name: None for name in LIMITS}
        self._asking = False
        self._asked_at = -1e9

    def values(self) -> dict[str, Any]:
        """Return the driver's last known drive values (None: not known yet)."""
        return dict(self._known)

    def ready(self, name: str) -> str:
        """Return '' when a change of ``name`` can be sent now, else why not."""
        if name == ENABLED:
            return ('' if self._enable.service_is_ready()
                    else f'{ENABLED}: no {self.driver} (its ~/enable service is not up)')
        return ('' if self._params.services_are_ready()
                else f'{name}: no {self.driver} (its parameter services are not up)')

    def poll(self, now_s: float) -> None:
        """Read the driver's values again, once a second (from a timer; ``now_s`` steady).

        ``amplitude`` and ``period``, and ``enabled`` from its ``start_enabled`` until a
        change through this view says otherwise (the driver publishes no enable state).
        """
        if self._asking or now_s - self._asked_at < REREAD_S or self.ready('amplitude'):
            return
        self._asking, self._asked_at = True, now_s
        names = [*FORWARDED, *LIMITS] + ([] if self._known[ENABLED] is not None
                                         else ['start_enabled'])
        self._params.get_parameters(names).add_done_callback(
            lambda f, n=names: self._on_values(f, n))

    def _on_values(self, future: Any, names: list[str]) -> None:
        from rclpy.parameter import parameter_value_to_python
        self._asking = False
        try:
            result = future.result()
        except Exception:  # (no answer: asked again at the next poll)
            return
        if result is None:
            return
        before = dict(self._known)
        for name, value in zip(names, result.values, strict=False):
            if name in LIMITS:
                self._limits[name] = parameter_value_to_python(value)
            else:
                self._known[ENABLED if name == 'start_enabled' else name] = \
                    parameter_value_to_python(value)
        if self._known != before:
            self._changed()

    def check(self, name: str, value: Any) -> str:
        """Return why the driver would refuse ``value`` for ``name`` ('' if not, as known).

        Its amplitude limit, ``max_voltage``, as driver_node checks it (read once a second
        with the values).
        """
        from ..settings.driver import amplitude_check
        limit = self._limits['max_voltage']
        if name == 'amplitude' and limit is not None:
            return amplitude_check(float(value), float(limit))
        return ''

    def set(self, name: str, value: Any) -> str:
        """Send one drive change; return '' when sent, else why it cannot be."""
        why = self.ready(name)
        if why:
            return why
        if name == ENABLED:
            from std_srvs.srv import SetBool
            self._enable.call_async(SetBool.Request(data=bool(value))).add_done_callback(
                lambda f, v=bool(value): self._on_enabled(f, v))
            return ''
        from rclpy.parameter import Parameter
        self._params.set_parameters([Parameter(name, value=value)]).add_done_callback(
            lambda f, n=name, v=value: self._on_set(f, n, v))
        return ''

    def _on_set(self, future: Any, name: str, value: Any) -> None:
        try:
            response = future.result()
        except Exception:  # (reported as no answer)
            response = None
        result = None if response is None else response.results[0]
        if result is None or not result.successful:
            why = 'no answer' if result is None else (result.reason or 'refused')
            self._report(f'parameter refused by {self.driver}: {name}: {why}')
            return
        self._known[name] = value
        self._changed()

    def _on_enabled(self, future: Any, value: bool) -> None:
        try:
            response = future.result()
        except Exception:  # (reported as no answer)
            response = None
        if response is None or not response.success:
            why = 'no answer' if response is None else response.message
            self._report(f'{self.driver} ~/enable {value}: {why}')
            return
        self._known[ENABLED] = value
        self._changed()
