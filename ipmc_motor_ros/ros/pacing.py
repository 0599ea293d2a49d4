"""sim_node's timing, ROS-free: the publish-tick schedule and event-rate counters."""

from __future__ import annotations

import math


class Pacer:
    """Schedule of publish ticks against a steady clock: no drift, bounded catch-up.

    Tick k is due at ``anchor + k * tick_s / rtf`` (wall). A late callback runs every tick
    due since (catch-up, counted in ``late_ticks``); a backlog beyond ``max_catchup_s`` of
    wall time is dropped and the schedule re-anchored (counted in ``overruns``: simulated
    time then lags the wall clock). ``rtf == 0``: free running, see :meth:`due`.
    """

    def __init__(self, tick_s: float, rtf: float, max_catchup_s: float = 0.25):
        self.tick_s = tick_s
        self.rtf = rtf
        self.max_catchup_s = max_catchup_s
        self.late_ticks = 0
        self.overruns = 0
        self._anchor = 0.0
        self._done = 0

    @property
    def timer_period_s(self) -> float:
        """Return the wall period of the timer that polls this schedule."""
        if self.rtf <= 0.0:
            return 0.0
        return max(self.tick_s / self.rtf, 0.002)

    def start(self, now_s: float) -> None:
        """Anchor the schedule so that ticks fall midway between timer callbacks."""
        self._anchor = now_s - 0.5 * self.timer_period_s
        self._done = 0

    def due(self, now_s: float) -> int:
        """Return how many ticks to run now (free running: -1, run until the budget)."""
        if self.rtf <= 0.0:
            return -1
        target = math.floor((now_s - self._anchor) * self.rtf / self.tick_s + 1e-9)
        n = target - self._done
        limit = max(1, math.ceil(self.max_catchup_s * self.rtf / self.tick_s))
        if n > limit:
            self.overruns += 1
            self._done = target - limit
            n = limit
        if n > 1:
            self.late_ticks += n - 1
        return max(n, 0)

    def ran(self, n: int) -> None:
        """Record that ``n`` ticks were run."""
        self._done += n


class RateCounter:
    """Counts events and reports their rate over the window since the last read."""

    def __init__(self, now_s: float):
        self.count = 0
        self._last_count = 0
        self._last_t = now_s

    def read(self, now_s: float) -> float:
        """Return the events per second since the last read (0 in a zero window)."""
        dt = now_s - self._last_t
        r = (self.count - self._last_count) / dt if dt > 0 else 0.0
        self._last_count, self._last_t = self.count, now_s
        return r
