"""What the sim and driver node files share: ``--help`` without ROS, spinning, shutdown."""

from __future__ import annotations

import os
import re
import sys
import time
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


class _quiet_stderr:
    """Send file descriptor 2 (C code's stderr too) to /dev/null while inside."""

    def __enter__(self) -> None:
        sys.stderr.flush()
        self._saved = os.dup(2)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)

    def __exit__(self, *exc: Any) -> None:
        os.dup2(self._saved, 2)
        os.close(self._saved)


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
        with _quiet_stderr():    # (rcl logs its own "Failed to parse" line: ours says why)
            rclpy.init(args=['params_probe', '--ros-args', '--params-file', path],
                       context=probe)
    except Exception as exc:  # rcl's RCLError (a RuntimeError) with the parser's message
        text = str(exc).replace('failed to initialize rcl: ', '')
        text = re.sub(r', at [^,]*\.c:\d+', '', text)          # rcl's source locations
        match = re.search(r'Error: (.*)', text)
        return f'not a ROS parameter file ({(match.group(1) if match else text).strip()})'
    rclpy.shutdown(context=probe)
    return ''


def params_files(argv: Sequence[str]) -> list[str]:
    """Return the ``--params-file`` paths of the ``--ros-args`` part of ``argv``."""
    out, in_ros = [], False
    for i, a in enumerate(argv):
        if a == '--ros-args':
            in_ros = True
        elif a == '--':
            in_ros = False
        elif in_ros and a == '--params-file' and i + 1 < len(argv):
            out.append(argv[i + 1])
    return out


def params_file_problems(argv: Sequence[str]) -> list[str]:
    """Return why each ``--params-file`` of ``argv`` that rcl would refuse is refused.

    rcl's own verdict (each file tried alone in a scratch context), in one line each.
    """
    return [f'--params-file {path}: {reason}' for path in params_files(argv)
            if (reason := _params_file_problem(path))]


def warn_files_without_section(node: Any, argv: Sequence[str]) -> None:
    """Warn for each ``--params-file`` with no section for ``node`` (rcl ignores them)."""
    from ..model.config import load_yaml
    from ..model.errors import ConfigError
    from ..settings.files import section_matches
    fqn = node.get_fully_qualified_name()
    for path in params_files(argv):
        try:
            keys = [k for k in load_yaml(path) if isinstance(k, str)]
        except ConfigError:
            continue                    # rcl took it; not ours to judge further
        if not any(section_matches(k, fqn) for k in keys):
            node.get_logger().warn(f'--params-file {path} has no section for {fqn} (keys: '
                                   f'{", ".join(keys[:5])}); nothing in it applies: key it '
                                   f'/**/{node.get_name()} to apply it in any namespace')


def one_line(text: str, limit: int = 400) -> str:
    """Return ``text`` on one line, at most ``limit`` characters."""
    flat = ' '.join(str(text).split())
    return flat if len(flat) <= limit else flat[:limit - 3] + '...'


#: How long after its start a node looks for another node of its own name: found in that
#: time, the younger of the two does not start (an older one only warns). Discovery takes
#: about 0.1 s here, but under load a missed first announcement waits for the next one
#: (seen: more than 3 s in a full test run), hence the margin.
DUPLICATE_WINDOW_S = 10.0
#: Before its first spin (no timer has run, nothing is published) a node waits this long
#: for the graph (localhost discovery takes about 0.1 s here) and looks for a namesake.
DISCOVERY_WAIT_S = 0.3
#: How long a namesake may be seen without its start mark before it counts as older (its
#: mark, a topic, is discovered a little after its node; a node not of this package has
#: none).
MARK_WAIT_S = 1.0
#: How often a node looks within the window (s), and after it for its whole life.
DUPLICATE_LOOK_S = (0.25, 2.0)
#: The start marks: a hidden topic per node, ``/_ipmc_started/<ns>/<name>/t<start ns>_p<pid>``.
MARK_PREFIX = '/_ipmc_started/'


class DuplicateWatch:
    """Watch the graph for another node of ``node``'s fully qualified name.

    Each node of this package marks its start in the graph (a hidden topic named after
    its start time and process id, ``MARK_PREFIX``), so that of two namesakes the younger
    knows it is: found before the spin or within ``DUPLICATE_WINDOW_S`` of its start,
    a namesake with an older mark, or without one for ``MARK_WAIT_S`` (not ours), stops
    this node (StartupError); two started at the same moment keep the older. Later, a
    namesake that arrives and stays is a warning (once while it stays), since both then
    share every topic, service and ``set_parameters`` call.
    """

    def __init__(self, node: Any, started_s: float) -> None:
        import os

        from std_msgs.msg import Empty
        self.node, self.started_s = node, started_s
        self.next_s = started_s
        self.warned = self.seen = False
        self.key = (time.time_ns(), os.getpid())
        # (the node's own name in the mark's name: namesakes' marks are found from the
        # topic names alone, never through the heavier per-topic endpoint queries)
        self._mine = MARK_PREFIX + node.get_fully_qualified_name().strip('/') + '/t'
        self.mark = f'{self._mine}{self.key[0]}_p{self.key[1]}'
        self._mark_pub = node.create_publisher(Empty, self.mark, 1)
        self._unmarked_since: float | None = None
        # younger namesakes' marks seen, and when each was last seen: one whose mark left
        # the graph is leaving (its node may leave it a little later), not a foreign node
        self._young_seen: dict[tuple[int, int], float] = {}
        self._leaving_until = 0.0       # (looked at often until then: one may stay)
        self._other = ''                # (what is known of the namesake that stops this one)

    def arm(self, now_s: float) -> None:
        """Start the window now (the first spin): the build before it does not use it up."""
        self.started_s = self.next_s = now_s

    def refuse(self) -> None:
        """Raise the younger node's StartupError, naming the other one as far as known."""
        from .params import StartupError
        raise StartupError(f'another node named {self.node.get_fully_qualified_name()} runs '
                           f'in this ROS domain ({self._other}); give this one another name '
                           '(-r __node:=NAME) or namespace (-r __ns:=/NS)')

    def _marks(self) -> list[tuple[int, int]]:
        """Return the start marks of the namesakes in the graph (not this node's)."""
        keys = []
        for topic, _ in self.node.get_topic_names_and_types():
            if not topic.startswith(self._mine) or topic == self.mark:
                continue
            try:
                t, pid = topic[len(self._mine):].split('_p')
                keys.append((int(t), int(pid)))
            except ValueError:
                pass
        return keys

    def _younger(self, now_s: float) -> bool:
        """Return whether a namesake in the graph is older than this node (or not ours).

        A namesake seen without a mark starts the ``MARK_WAIT_S`` clock, which a graph
        query that misses it for a moment (under load) does not reset. A younger one whose
        mark was seen and is gone is leaving (the graph may drop its mark before its node).
        """
        others = duplicates_of(self.node)
        if others <= 0:
            return False
        marks = self._marks()
        older = [k for k in marks if k < self.key]
        if older:
            t_ns, pid = min(older)
            self._other = (f'process {pid} on its host, started '
                           f'{(self.key[0] - t_ns) * 1e-9:.1f} s before this one')
            return True
        for k in marks:
            if k > self.key:
                self._young_seen[k] = now_s
        leaving = sum(1 for k, seen in self._young_seen.items()
                      if k not in marks and now_s - seen < 4 * MARK_WAIT_S)
        if leaving:
            self._leaving_until = now_s + 4 * MARK_WAIT_S
        if len(marks) + leaving >= others:
            self._unmarked_since = None
            return False                  # every namesake is younger: they stop
        if self._unmarked_since is None:
            self._unmarked_since = now_s
        self._other = 'without the start mark of this package\'s nodes'
        return now_s - self._unmarked_since >= MARK_WAIT_S

    def before_spin(self, stop: Sequence[int]) -> None:
        """Wait for the graph, then refuse when this node is the younger.

        ``DISCOVERY_WAIT_S``, longer while a namesake's mark is awaited (``MARK_WAIT_S``).
        """
        end = time.monotonic() + DISCOVERY_WAIT_S
        while not stop:
            now = time.monotonic()
            if self._younger(now):
                self.refuse()
            if now >= end and (self._unmarked_since is None
                               or now - self._unmarked_since >= 2 * MARK_WAIT_S):
                return                  # (a namesake gone meanwhile: look() goes on)
            time.sleep(0.02)            # (a poll of the graph, bounded: see _younger)

    def look(self, now_s: float) -> None:
        """Look when due: refuse within the window, warn once after it."""
        if now_s < self.next_s:
            return
        young = now_s - self.started_s < DUPLICATE_WINDOW_S
        pending = ((self._unmarked_since is not None  # (seen in the window, mark awaited)
                    and now_s - self._unmarked_since < 4 * MARK_WAIT_S)
                   or now_s < self._leaving_until)    # (one taken for leaving may stay)
        self.next_s = now_s + DUPLICATE_LOOK_S[0 if young or pending else 1]
        if young or pending:
            if self._younger(now_s):
                self.refuse()
            return
        others = duplicates_of(self.node)
        if others > 0 and self.seen and not self.warned:    # (seen twice: it stays; one
            self.node.get_logger().warn(                     # of ours would have gone)
                f'another node named {self.node.get_fully_qualified_name()} joined this ROS '
                'domain: both now take its topics, services and set_parameters calls (one '
                'of ours refuses to start beside a running one; this one runs on)')
            self.warned = True
        if others <= 0:
            self.warned = False
        self.seen = others > 0


def watch_of(node: Any) -> DuplicateWatch:
    """Return ``node``'s DuplicateWatch, made (its start mark published) at the first call.

    A ManagedNode (sim_node, driver_node) calls it as soon as its rcl node exists, before
    its build: a namesake then finds it marked while it builds (sim_node's build takes a
    second or more, longer than ``MARK_WAIT_S``), not taken for a foreign node. spin_node
    gets the same watch (or makes one) and starts its window at the first spin.
    """
    watch = getattr(node, '_duplicate_watch', None)
    if watch is None:
        watch = DuplicateWatch(node, time.monotonic())
        node._duplicate_watch = watch
    return watch


def duplicates_of(node: Any) -> int:
    """Return how many other nodes in the graph have ``node``'s fully qualified name."""
    me = (node.get_name(), node.get_namespace())
    return sum(1 for n in node.get_node_names_and_namespaces() if n == me) - 1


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

    A bad start exits 2 with one line on stderr, as an rcl node refuses bad arguments: a
    ``--params-file`` rcl cannot read, a bad override or model (StartupError from the
    node), another node of the same name found before the first spin or within
    ``DUPLICATE_WINDOW_S`` of the start (``DuplicateWatch``). A params file with no section
    for the node, an unknown override, a namesake arriving later: a warning.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from ..model.errors import ModelError
    from . import signals

    signals.install()                # (a console script installed it before its imports)
    stop = signals.STOP
    argv = list(sys.argv if args is None else args)
    problems = params_file_problems(argv)
    if problems:                     # rcl would refuse the command line: say why, once
        print(f'error: {one_line(problems[0])}', file=sys.stderr)
        return 2
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:      # rcl: bad --ros-args
        print(f'error: {one_line(exc)}', file=sys.stderr)
        return 2
    node = None
    executor = None
    code = 0
    try:
        node = make_node()
        warn_files_without_section(node, argv)
        executor = None
        if events_executor and os.environ.get('IPMC_EXECUTOR', '') != 'single':
            try:
                from rclpy.experimental import EventsExecutor
                executor = EventsExecutor()
            except ImportError:
                executor = None
        if executor is None:
            executor = SingleThreadedExecutor()
        watch = watch_of(node)          # (a ManagedNode's: made before its build)
        watch.arm(time.monotonic())      # (the window from the spin, as before)
        watch.before_spin(stop)
        executor.add_node(node)
        while rclpy.ok() and not stop:
            executor.spin_once(timeout_sec=0.05)
            watch.look(time.monotonic())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ModelError as exc:        # StartupError, ConfigError: a bad start, in one line
        print(f'error: {one_line(exc)}', file=sys.stderr)
        code = 2
    finally:                         # (the handlers stay: a second Ctrl-C changes nothing)
        if node is not None and code == 0:   # (a node refused at start sends nothing)
            on_exit = getattr(node, 'on_exit', None)
            if on_exit is not None and rclpy.ok():
                try:
                    on_exit()
                except Exception as exc:  # shutting down anyway
                    print(f'warning: on_exit failed: {one_line(exc)}', file=sys.stderr)
        if executor is not None:         # before the node goes (the events executor's
            try:                         # thread must not hold it: a hang otherwise)
                executor.shutdown(timeout_sec=2.0)
            except Exception:  # noqa: BLE001 (shutting down anyway)
                pass
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        signals.install()            # (rclpy's shutdown puts back the handlers it found)
    return code
