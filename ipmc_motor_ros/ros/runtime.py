"""What the sim and driver node files share: ``--help`` without ROS, spinning, shutdown."""

from __future__ import annotations

import os
import re
import sys
from typing import Any, Callable, Sequence

from .params import ParamSpec, load_defaults, usage_text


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


_STARTUP_REFUSALS: list[str] = []


def startup_refusals() -> list[str]:
    """Return, once, what :func:`spin_node` dropped from the command line (for the node)."""
    taken = list(_STARTUP_REFUSALS)
    _STARTUP_REFUSALS.clear()
    return taken


def _params_file_problem(path: str) -> str:
    """Return why rcl would refuse ``--params-file path`` ('' if it takes it)."""
    if not os.path.exists(path):
        return 'no such file'
    if not os.path.isfile(path):
        return 'not a file'
    if not os.access(path, os.R_OK):
        return 'cannot be read'
    import rclpy
    from rclpy.context import Context

    probe = Context()        # rcl itself is the judge of the file's format
    try:
        rclpy.init(args=['params_probe', '--ros-args', '--params-file', path], context=probe)
    except Exception as exc:  # rcl's RCLError (a RuntimeError) with the parser's message
        text = str(exc).replace('failed to initialize rcl: ', '')
        text = re.sub(r', at [^,]*\.c:\d+', '', text)          # rcl's source locations
        match = re.search(r'Error: (.*)', text)
        return f'not a ROS parameter file ({(match.group(1) if match else text).strip()})'
    rclpy.shutdown(context=probe)
    return ''


def startup_diagnostics(level: int, msgs: list[str], model_fallback: Any,
                        params_file_refused: Any, error_level: int) -> int:
    """Add the start-up refusals to a node's diagnostics; return the new level."""
    if model_fallback:
        level = error_level
        msgs.append('model_config refused at start')
    if params_file_refused:
        level = error_level
        msgs.append('params file refused at start')
    return level


def drop_unusable_params_files(argv: list[str]) -> tuple[list[str], list[str]]:
    """Remove each ``--params-file FILE`` that rcl would refuse; return (kept args, reasons).

    rcl refuses the whole command line for a missing, unreadable or malformed parameter file
    ("Couldn't parse params file") and the node could not start. The long-running nodes
    keep running on bad input instead: the file is dropped, the node starts on its shipped
    defaults and reports the problem (log line, ``parameters_refused``, ERROR diagnostics).
    Each file is tried alone with rcl in a scratch context, so the verdict is rcl's own.
    """
    kept: list[str] = []
    reasons: list[str] = []
    in_ros = False
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == '--ros-args':
            in_ros = True
        elif a == '--':
            in_ros = False
        elif in_ros and a == '--params-file' and i + 1 < len(argv):
            path = argv[i + 1]
            reason = _params_file_problem(path)
            if reason:
                reasons.append(f'--params-file {path}: {reason}; ignored, shipped defaults used')
                i += 2
                continue
        kept.append(a)
        i += 1
    return kept, reasons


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
    ``on_exit`` runs (the driver publishes 0 V there); SIGINT and SIGTERM set a flag
    that ends the spin loop within one 50 ms spin (never an exception inside a callback).
    """
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from ..model.errors import ConfigError

    stop: list[int] = []

    def _interrupt(signum: int, frame: Any) -> None:
        stop.append(signum)

    kept, reasons = drop_unusable_params_files(list(sys.argv if args is None else args))
    _STARTUP_REFUSALS[:] = reasons
    for reason in reasons:
        print(f'error: {reason}', file=sys.stderr)
    try:
        rclpy.init(args=kept, signal_handler_options=SignalHandlerOptions.NO)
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
            on_exit = getattr(node, 'on_exit', None)
            if on_exit is not None and rclpy.ok():
                try:
                    on_exit()
                except Exception as exc:  # shutting down anyway
                    print(f'warning: on_exit failed: {exc}', file=sys.stderr)
            node.destroy_node()
        rclpy.try_shutdown()
    return code


