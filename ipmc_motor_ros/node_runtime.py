"""What the sim and driver node files share: ``--help`` without ROS, spinning, shutdown."""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, Sequence

from .ros_params import ParamSpec, load_defaults, usage_text


class LazyNodeClass:
    """Build a Node subclass on first use, so ``--help`` needs no rclpy import."""

    def __init__(self, builder: Callable[[], type]):
        self._builder = builder
        self._cls: type | None = None

    def __call__(self) -> type:
        """Return the (cached) node class."""
        if self._cls is None:
            self._cls = self._builder()
        return self._cls


def node_usage(node_name: str, doc: str, specs: Sequence[ParamSpec], topics: Any,
               services: Any) -> str:
    """Return a node's ``--help`` text from its module docstring, specs and interfaces."""
    try:
        defaults = load_defaults(node_name, specs)
    except Exception as exc:  # still print the help without the shipped file
        defaults = {}
        print(f'warning: {exc}', file=sys.stderr)
    return usage_text(node_name, doc.strip().split('\n\n')[1].replace('\n', ' '),
                      specs, defaults, topics, services)


def run_main(args: list[str] | None, usage: Callable[[], str],
             make_node: Callable[[], Any], events_executor: bool = False) -> int:
    """Console-script body: print ``usage()`` for --help, else spin ``make_node()``."""
    argv = sys.argv if args is None else args
    if wants_help(argv):
        sys.stdout.write(usage())
        return 0
    return spin_node(make_node, args, events_executor=events_executor)


def wants_help(argv: list[str]) -> bool:
    """Return True when ``--help``/``-h`` appears before any ``--ros-args``."""
    head = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    return '--help' in head or '-h' in head


def spin_node(make_node: Callable[[], Any], args: list[str] | None,
              events_executor: bool = False) -> int:
    """Init rclpy, spin one node until Ctrl-C/SIGTERM or shutdown, clean up; exit code.

    ``events_executor``: use ``rclpy.experimental.EventsExecutor`` (about half the CPU of
    the single-threaded executor for the sim's many publishers and steady timers); the
    environment variable ``IPMC_EXECUTOR=single`` forces the single-threaded one.

    rclpy's own signal handlers are off so that the context is still valid when the node's
    ``on_shutdown`` runs (the driver publishes 0 V there); SIGINT and SIGTERM set a flag
    that ends the spin loop within one 50 ms spin (never an exception inside a callback).
    """
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from .model.errors import ConfigError

    stop: list[int] = []

    def _interrupt(signum: int, frame: Any) -> None:
        stop.append(signum)

    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:      # rcl: bad --ros-args, a missing --params-file
        print(f'error: {exc}'.strip(), file=sys.stderr)
        return 2
    previous = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    node = None
    code = 0
    try:
        node = make_node()
        executor = None
        if events_executor and os.environ.get('IPMC_EXECUTOR', '') != 'single':
            try:
                from rclpy.experimental import EventsExecutor
                executor = EventsExecutor()
            except ImportError:
                executor = None
        if executor is None:
            executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
        if node is not None:
            on_exit = getattr(node, 'on_shutdown', None)
            if on_exit is not None and rclpy.ok():
                try:
                    on_exit()
                except Exception as exc:  # shutting down anyway
                    print(f'warning: on_shutdown failed: {exc}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return code


