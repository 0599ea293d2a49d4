"""The recorder's log times under ``use_sim_time``: the graph's time of each message; pure.

A message's log time is the newest /clock received before it (by the DDS receive times):
each drain takes the /clock messages waiting first (the recorder's own timing
subscription's and the recorded ones), so a batch of data that came in before them is
not logged at a clock of the past, or after. A message received before any /clock at all
takes the first of the batch (else the node's clock). Never the clock at the drain: a
drain that comes late (a busy start) would log every waiting message at its time.
"""

from __future__ import annotations

import bisect
from typing import Callable


class LogTimes:
    """The /clock entries of one drain and the newest clock of the earlier ones."""

    def __init__(self) -> None:
        self.clock_ns = -1                            # the newest /clock so far (-1: none)
        self._batch: list[tuple[int, int]] = []       # (received ns, clock ns), sorted

    def begin(self) -> None:
        """Start a drain."""
        self._batch = []

    def add_clock(self, received_ns: int, clock_ns: int) -> None:
        """Take a /clock message of this drain (call :meth:`sort` after a stream)."""
        self._batch.append((received_ns, clock_ns))

    def sort(self) -> None:
        """Order the drain's clocks by their receive times (both streams merged)."""
        self._batch.sort()

    def of(self, received_ns: int, fallback_ns: Callable[[], int]) -> int:
        """Return the log time of a data message received at ``received_ns``.

        ``fallback_ns()``: the node's clock, for a message before any /clock at all.
        """
        k = bisect.bisect_right(self._batch, (received_ns, 1 << 63))
        if k:
            return max(self.clock_ns, self._batch[k - 1][1])
        if self.clock_ns >= 0:
            return self.clock_ns
        return self._batch[0][1] if self._batch else max(0, fallback_ns())

    def end(self) -> None:
        """End a drain: its newest clock is the one the next drain starts from."""
        if self._batch:
            self.clock_ns = max(self.clock_ns, max(c for _, c in self._batch))
