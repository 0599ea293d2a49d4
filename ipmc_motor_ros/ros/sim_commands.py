"""sim_node's phase_voltages: checked, clipped to max_voltage, delayed, watched.

:class:`Commands` takes a message (``conversions.voltages_from_msg`` refuses a malformed
or out-of-range one, the last good command stays), clips it in the one place the node
clips (``conversions.clamp_voltages``), passes it through ``fault.command_delay`` and
says what to apply at a tick: the command, or 0 V once the watchdog finds it stale. It
counts in the run's :class:`.sim_diagnostics.Counters` and returns lines to log; no graph.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import conversions as conv
from .watchdog import CommandWatchdog


class Commands:
    """The command path of one sim node."""

    def __init__(self, n: int, inputs: Any, count: Any) -> None:
        self.n, self.inputs, self.count = n, inputs, count
        self.watchdog = CommandWatchdog(0.0)
        self.last = np.zeros(n)             # the command in force at the last tick

    def receive(self, msg: Any, s: Any, wall_s: float, sim_s: float) -> str:
        """Take a phase_voltages message; return '' or why it was refused."""
        c = self.count
        chk = conv.voltages_from_msg(msg, self.n, s.reject_voltage_v)
        if not chk.ok:
            c.reject(chk.kind, chk.reason)
            return f'command refused, keeping the last good one: {chk.reason}'
        cmd, c.saturated_now = conv.clamp_voltages(chk.value, s.max_voltage_v)
        self.inputs.delay.send(sim_s, cmd)
        self.watchdog.command(wall_s, sim_s)
        c.commands += 1
        return ''

    def applied(self, wall_s: float, sim_s: float, timeout_s: float) -> tuple[np.ndarray, str]:
        """Return the voltages to apply now and, when the watchdog trips now, its line."""
        self.last = self.inputs.delay.at(sim_s)        # (fault.command_delay: a late one)
        apply, tripped = self.watchdog.check(wall_s, sim_s)
        line = (f'watchdog: no valid phase_voltages for {self.watchdog.age_s(wall_s):.3f} s '
                f'(command_timeout {timeout_s:g} s); applying 0 V') if tripped else ''
        return (self.last if apply else np.zeros(self.n)), line

    def commanded(self, volts: np.ndarray) -> bool:
        """Return whether ``volts`` (from :meth:`applied`) is the command, not 0 V."""
        return volts is self.last
