"""The stop flag of the long-running nodes: SIGINT and SIGTERM set it, nothing raises.

Imports nothing heavy, so that a console script installs it on its first line
(``entry.py``), before numpy, numba or rclpy load: a Ctrl-C to the process group (what a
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


class Interrupted(KeyboardInterrupt):
    """A stop asked for during a long pure-Python step (the kernel compile), raised there."""


class interruptible:  # noqa: N801 (a context manager, named as one is used)
    """Make SIGINT and SIGTERM raise :class:`Interrupted` inside, at once.

    A stop already asked for raises on entry; outside, the signals only set :data:`STOP`.

    Only where :func:`install` put the stop flag (a node's process, not a test's or a
    library user's) and for long steps run from Python (the model's build and numba's
    compiler, in a constructor or in a managed node's configure on the Python
    single-threaded executor): never in a callback the events executor's C++ thread
    calls, where an exception raised by a handler aborts the process.
    """

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled and signal.getsignal(signal.SIGINT) is _flag

    def __enter__(self) -> None:
        if not self.enabled:
            return
        if STOP:
            raise Interrupted()
        self._previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        for s in self._previous:
            signal.signal(s, _raise)

    def __exit__(self, *exc: Any) -> None:
        if self.enabled:
            for s, h in self._previous.items():
                signal.signal(s, h)


def _raise(signum: int, frame: Any) -> None:
    STOP.append(signum)
    raise Interrupted()
