"""The stop flag of the long-running nodes: SIGINT and SIGTERM set it, nothing raises.

Imports nothing heavy, so that a console script installs it on its first line
(``nodes/entry.py``), before numpy, numba or rclpy load: a Ctrl-C to the process group (what a
terminal and ``ros2 launch`` send, often twice) during the imports, the kernel compile,
the spin or the 0 V on exit then ends the node cleanly, never as a KeyboardInterrupt
inside rclpy's C++ (which aborts the process) or a traceback.
"""

from __future__ import annotations

import signal
from typing import Any

#: The signals received, in order (a list: appending is safe in a handler).
STOP: list[int] = []


def _flag(signum: int, frame: Any) -> None:
    STOP.append(signum)


def install() -> None:
    """Make SIGINT and SIGTERM set :data:`STOP` (and nothing else) from now on."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _flag)


def stopped() -> bool:
    """Return whether a stop was asked for."""
    return bool(STOP)


def ignore() -> None:
    """Ignore SIGINT and SIGTERM from now on: the process is exiting.

    (Python's finalization resets its own handlers to the default, which kills the
    process on a second Ctrl-C during the last teardown; an ignored signal stays ignored.)
    """
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)


class interruptible:  # noqa: N801 (a context manager, named as one is used)
    """Inside, SIGINT and SIGTERM end the process at once: ``cleanup()``, then exit 0.

    For the one step no exception may cut short: numba's compiler, interrupted by an
    exception, leaves its state broken (a later compile fails with a RuntimeError and a
    traceback). So a stop asked for while the kernels compile (on entry, or during) runs
    ``cleanup`` (the node leaves the ROS graph: its context is shut down), says so on
    stderr and exits the process with status 0, without unwinding. numba writes each
    cache file whole or not at all, so the next start compiles what is missing.

    Only where :func:`install` put the stop flag (a node's process, not a test's or a
    library user's); outside, the signals only set :data:`STOP`.
    """

    def __init__(self, enabled: bool = True, cleanup: Any = None,
                 what: str = 'the start') -> None:
        self.enabled = enabled and signal.getsignal(signal.SIGINT) is _flag
        self.cleanup, self.what = cleanup, what

    def _exit(self, *_: Any) -> None:
        import os
        import sys
        # a second signal now (a terminal's Ctrl-C and launch's SIGTERM come together) must
        # not run this again inside the cleanup: rclpy's try_shutdown holds a lock, and the
        # second run waiting on it hung the process until it was killed
        ignore()
        try:
            if self.cleanup is not None:
                self.cleanup()
        except BaseException:  # noqa: BLE001 (exiting anyway)
            pass
        try:
            sys.stdout.flush()
            sys.stderr.write(f'stopped during {self.what} (signal)\n')
            sys.stderr.flush()
        finally:
            os._exit(0)

    def __enter__(self) -> None:
        if not self.enabled:
            return
        if STOP:
            self._exit()
        self._previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        for s in self._previous:
            signal.signal(s, self._exit)

    def __exit__(self, *exc: Any) -> None:
        if self.enabled:
            for s, h in self._previous.items():
                signal.signal(s, h)
