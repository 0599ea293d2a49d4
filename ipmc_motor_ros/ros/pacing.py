"""sim_node's timing, ROS-free: the publish-tick schedule and event-rate counters."""

from __future__ import annotations

import math
from typing import Callable

#: Wall time one timer callback may spend running ticks: services, parameter sets and the
#: other timers are served between callbacks, so they answer within a few of these.
TICK_BUDGET_S = 0.02

#: A tick callback that starts sooner than this after the last one ended is a timer event
#: queued while that one ran (the events executor queues one per expiry): it returns at
#: once, so that a backlog drains in microseconds and the other callbacks are served.
STALE_EVENT_S = 0.0005

#: The period of sim_node's diagnostics timer (s).
DIAGNOSTICS_PERIOD_S = 1.0

#: Bounds of the poll timer's period: at least 2 ms (a faster rclpy timer only adds jitter),
#: at most 50 ms (a slow real-time factor polls a schedule rather than waiting a tick out,
#: so every factor down to 1e-300 is a period a timer can express).
TIMER_PERIOD_RANGE_S = (0.002, 0.05)


class Pacer:
    """Schedule of publish ticks against a steady clock: no drift, bounded catch-up.

    Tick k is due at ``anchor + k * tick_s / rtf`` (wall). A late callback runs every tick
    due since (catch-up, counted in ``late_ticks``); a backlog beyond ``max_catchup_s`` of
    wall time is dropped and the schedule re-anchored (counted in ``overruns``: simulated
    time then lags the wall clock). ``rtf == 0``: free running, see :meth:`due`.
    :meth:`run` runs what is due within ``TICK_BUDGET_S`` of wall time and drops the rest
    (an overrun), so that at any factor one callback ends within the budget and a tick.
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
        """Return the wall period of the timer that polls this schedule.

        Free running too polls at the shortest period: each callback runs ticks for
        ``TICK_BUDGET_S``, after which the timer is due again at once; a zero-period timer
        kept the events executor's queue so full that the diagnostics timer's expiries came
        in bursts, seconds late, each burst read as rates over microseconds.
        """
        lo, hi = TIMER_PERIOD_RANGE_S
        if self.rtf <= 0.0:
            return lo
        return min(max(self.tick_s / self.rtf, lo), hi)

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

    def run(self, now_s: float, tick: Callable[[], None], clock: Callable[[], float],
            budget_s: float = TICK_BUDGET_S) -> int:
        """Run the ticks due at ``now_s`` (``clock`` reads the same steady clock); return how many.

        At most ``budget_s`` of wall time (checked after each tick): what is left is dropped
        and counted as an overrun. Free running: ticks until the budget is used.
        """
        n = self.due(now_s)
        if n < 0:
            k = 0
            while True:
                tick()
                k += 1
                if clock() - now_s >= budget_s:
                    return k
        for k in range(n):
            tick()
            if k + 1 < n and clock() - now_s >= budget_s:
                self.overruns += 1
                self._done += n
                return k + 1
        self._done += n
        return n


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
