"""The command watchdog of sim_node, as plain logic (no rclpy): unit-tested without DDS.

A command goes stale when it is older than ``timeout_s`` both in wall-clock time and in
simulated time (so a slow or paused simulation does not trip it, nor a fast one before the
wall clock has passed the timeout). A stale command is replaced by 0 V until the next one.
"""

from __future__ import annotations

#: The watchdog's states, as sim_node's diagnostics report them.
OFF, NO_COMMAND, OK, TIMED_OUT = 'off', 'no command yet', 'ok', 'timed out'


class CommandWatchdog:
    """Track the last valid command's age; say whether it may still be applied."""

    def __init__(self, timeout_s: float):
        self.timeout_s = float(timeout_s)
        self.state = OFF if self.timeout_s <= 0.0 else NO_COMMAND
        self.trips = 0
        self.trip_age_s = -1.0          # the command's age when the watchdog last tripped
        self._wall: float | None = None
        self._sim = 0.0

    def set_timeout(self, timeout_s: float) -> None:
        """Change the timeout (0 or less: off); the last command's times are kept."""
        self.timeout_s = float(timeout_s)

    def command(self, wall_s: float, sim_s: float) -> None:
        """Record that a valid command arrived at these times."""
        self._wall = wall_s
        self._sim = sim_s

    def age_s(self, wall_s: float) -> float:
        """Return the last command's wall-clock age, or -1 if none came."""
        return -1.0 if self._wall is None else wall_s - self._wall

    def check(self, wall_s: float, sim_s: float) -> tuple[bool, bool]:
        """Return ``(apply, tripped_now)``.

        ``apply``: the last command may still be applied; ``tripped_now``: it went stale
        just now (the moment to log it, once).
        """
        if self.timeout_s <= 0.0:
            self.state = OFF
            return True, False
        if self._wall is None:
            self.state = NO_COMMAND
            return False, False
        stale = (wall_s - self._wall > self.timeout_s
                 and sim_s - self._sim > self.timeout_s)
        if not stale:
            self.state = OK
            return True, False
        tripped = self.state != TIMED_OUT
        if tripped:
            self.trips += 1
            self.trip_age_s = wall_s - self._wall
        self.state = TIMED_OUT
        return False, tripped
