"""recorder_node: record the suite's topics to a rosbag2-compatible MCAP bag.

Subscribes raw (serialized CDR, ``raw=True``) to each configured topic as soon as a publisher
appears (late joiners and vanished publishers never stop the recording), with a QoS adapted
to the offered ones, and writes the wire bytes with log time = receive time (under
``use_sim_time``: the graph's time, the newest /clock) and publish time = source time (from
the message info) through :class:`ipmc_motor_ros.bag.BagWriter`.

Receive path: the subscriptions are not run by an executor; one wait set holds them and every
wake-up drains each subscription (``take_message`` until empty). That keeps the message info
(which ``rclpy.experimental.EventsExecutor`` does not deliver) at a higher rate than the
events executor; parameter services and the discovery timer run on a single-threaded
executor between batches. SIGINT/SIGTERM finish the bag (summary, ``metadata.yaml``).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from datetime import datetime
from pathlib import Path

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg

from ..bag.errors import BagError
from ..bag.writer import BagWriter
from ..ros import signals
from ..ros.bag_qos import import_message, qos_to_dict, subscription_qos
from ..ros.bag_receive import NotByExecutor, candidates, caught_up, drain, ignore
from ..ros.log_time import LogTimes
from ..ros.params import StartupError, declare_read_only, params_help
from ..settings.recorder import RecorderSettings

NODE_NAME = 'recorder_node'

#: The parameters (all read-only; defaults in config/recorder_node.yaml).
SPECS = RecorderSettings.specs()

def default_output() -> str:
    """Return ``runs/<timestamp>`` (local time, seconds resolution)."""
    return str(Path('runs') / datetime.now().strftime('%Y%m%d-%H%M%S'))



class RecorderNode(Node):
    """Record topics to a bag; call :meth:`run` to receive until shutdown."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)

        s = self.settings = declare_read_only(self, RecorderSettings)
        output, topics = s.output, s.topics
        self.all_topics = s.all_topics
        self.discovery_period = s.discovery_period_s
        self.queue_depth = s.queue_depth
        self.max_duration = s.max_duration_s
        self.status_period = s.status_period_s

        self.wanted = []
        for name in topics:
            try:
                self.wanted.append(self.resolve_topic_name(name))
            except Exception as exc:  # noqa: BLE001 (rclpy raises several validation errors)
                raise BagError(f'invalid topic name {name!r}: {exc}') from None
        self.output = Path(output or default_output())
        self.writer = BagWriter(self.output, chunk_size=s.chunk_size_bytes,
                                chunk_interval=s.chunk_interval_s,
                                max_file_size=s.max_file_size_bytes, compression=s.compression)
        self._group = NotByExecutor()
        self._subs: list[tuple[object, int]] = []  # (subscription, topic id)
        self._subscribed: set[str] = set()
        self._failed: set[str] = set()
        self._changed = True
        self.error: str | None = None
        self.stop_requested = False
        self._wake = GuardCondition(None, None, context=self.context)
        # under use_sim_time the log time is the graph's time: the newest /clock received
        # before the message. A /clock subscription of its own from the start (best effort:
        # it matches any publisher; never recorded) so that the clock is known before the
        # first data arrive, whenever discovery subscribes the recorded /clock
        self._sim_time = bool(self.get_parameter('use_sim_time').value)
        self._log_times = LogTimes()
        self._timing = None
        if self._sim_time:
            self._timing = self.create_subscription(
                ClockMsg, '/clock', ignore,
                QoSProfile(depth=self.queue_depth, reliability=ReliabilityPolicy.BEST_EFFORT,
                           durability=DurabilityPolicy.VOLATILE),
                raw=True, callback_group=self._group)
        # discovery runs from run()'s loop on the monotonic clock: a timer on the node clock
        # would never fire with use_sim_time before /clock arrives
        self.get_logger().info(
            f'recording to {self.output} '
            f'({"all topics" if self.all_topics else ", ".join(self.wanted)})')

    # -- discovery -----------------------------------------------------------------------
    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher and is not yet recorded."""
        names_types = dict(self.get_topic_names_and_types())
        for topic in candidates(names_types, self.wanted if not self.all_topics else None,
                                self._subscribed | self._failed):
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            self._subscribe(topic, names_types[topic], infos)

    def _subscribe(self, topic: str, types: list[str], infos: list) -> None:
        msgtype = types[0]
        if len(types) > 1:
            self.get_logger().warning(f'{topic} has several types {types}: recording {msgtype}')
        try:
            cls = import_message(msgtype)
            offered = [i.qos_profile for i in infos if i.topic_type == msgtype]
            type_hash = next((str(i.topic_type_hash) for i in infos
                              if i.topic_type == msgtype), '')
            tid = self.writer.add_topic(topic, msgtype,
                                        qos_profiles=[qos_to_dict(q) for q in offered],
                                        type_hash='' if type_hash == 'INVALID' else type_hash)
        except BagError as exc:
            self._failed.add(topic)
            self._failure = f'{topic}: {exc}'
            self.get_logger().error(f'not recording {topic}: {exc}')
            if not self.all_topics and set(self.wanted) <= self._failed:
                self.error = f'cannot record any of its topics ({self._failure})'
                self.get_logger().error(self.error)
                self.request_stop()
            return
        qos = subscription_qos(offered, self.queue_depth)
        sub = self.create_subscription(cls, topic, ignore, qos, raw=True,
                                       callback_group=self._group)
        # /clock first: drain() takes the waiting clock messages before the data
        self._subs.insert(0 if topic == '/clock' else len(self._subs), (sub, tid))
        self._subscribed.add(topic)
        self._changed = True
        self.get_logger().info(
            f'recording {topic} [{msgtype}] ({qos.reliability.name.lower()}, '
            f'{qos.durability.name.lower()})')

    # -- receiving -----------------------------------------------------------------------
    def request_stop(self, *_: object) -> None:
        """Ask :meth:`run` to drain, then return (safe from a signal handler)."""
        self.stop_requested = True
        try:
            self._wake.trigger()
        except Exception:  # noqa: BLE001 (context already gone: the loop sees the flag)
            pass

    def _final_drain(self, quiet: float = 0.2, limit: float = 2.0,
                     least: float = 0.05) -> None:
        """Take what was in flight at the stop: each topic until it is ``caught_up``.

        At least ``least`` s (a moment for the transport), at most ``limit`` s; a topic
        whose one publisher goes on is caught up at its first message sent after the stop,
        so a stop beside running publishers takes a fraction of a second, not ``limit``.
        """
        stop_ns = time.time_ns()
        start = time.monotonic()
        tids = [tid for _, tid in self._subs]
        # (the topics of one writer, judged once at the stop: not a graph query per pass)
        single = [tid for sub, tid in self._subs if sub.get_publisher_count() == 1]
        newest: dict[int, int] = {}
        counts: dict[int, int] = {}
        heard: dict[int, float] = {}          # (when each topic last gave a message)
        while self.context.ok():
            before = dict(counts)
            self.drain(newest, counts)
            now = time.monotonic()
            for tid, n in counts.items():
                if before.get(tid) != n:
                    heard[tid] = now
            silent = {tid: now - heard.get(tid, start) for tid in tids}
            if now - start >= limit or (now - start >= least and caught_up(
                    tids, stop_ns, newest, silent, quiet, single)):
                return
            time.sleep(0.01)

    def _node_clock_ns(self) -> int:
        return int(self.get_clock().now().nanoseconds)

    def drain(self, newest: dict[int, int] | None = None,
              counts: dict[int, int] | None = None) -> int:
        """Take and write every message waiting on every subscription; return the count.

        Under use_sim_time a message's log time is the graph's time (ros/log_time.py).
        """
        return drain(self._subs, self._timing, self._sim_time, self._log_times,
                     self.writer.write, self._node_clock_ns, newest, counts)

    def run(self, executor: SingleThreadedExecutor | None = None) -> None:
        """Receive and write until shutdown, ``max_duration`` or a write error."""
        executor = executor or SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        wake = self._wake
        wait_set = None
        started = last_house = last_status = last_discovery = time.monotonic()
        try:
            self.discover()
            while self.context.ok() and not self.stop_requested:
                if self._changed or wait_set is None:
                    wait_set = _rclpy.WaitSet(len(self._subs), 1, 0, 0, 0, 0,
                                              self.context.handle)
                    self._changed = False
                wait_set.clear_entities()
                for sub, _ in self._subs:
                    wait_set.add_subscription(sub.handle)
                wait_set.add_guard_condition(wake.handle)
                wait_set.wait(50_000_000)
                if self.stop_requested:
                    break
                self.drain()
                now = time.monotonic()
                if now - last_house >= 0.05:
                    last_house = now
                    self.writer.flush_due(now)
                    for _ in range(10):  # parameter services
                        executor.spin_once(timeout_sec=0.0)
                    if now - last_discovery >= self.discovery_period:
                        last_discovery = now
                        self.discover()
                    if self.max_duration > 0 and now - started >= self.max_duration:
                        self.get_logger().info(f'max_duration {self.max_duration} s reached')
                        break
                    if self.status_period > 0 and now - last_status >= self.status_period:
                        last_status = now
                        self.get_logger().info(
                            f'{self.writer.message_count} messages on '
                            f'{len(self._subs)} topics')
            self._final_drain()
        except BagError as exc:
            self.error = str(exc)
            self.get_logger().error(f'recording stopped: {exc}')
        except ExternalShutdownException:
            pass
        finally:
            executor.remove_node(self)

    def finish(self) -> int:
        """Close the bag and log what it holds; return the exit status (0 when all went well)."""
        result = self.writer.close()
        counts = ', '.join(f'{t} {n}' for t, n in sorted(result.topics.items()))
        print(f'[{NODE_NAME}] bag {result.path}: {result.message_count} messages in '
              f'{result.duration_s:.1f} s ({counts or "no topics"})', file=sys.stderr,
              flush=True)
        for error in result.errors:
            print(f'[{NODE_NAME}] error: {error}', file=sys.stderr, flush=True)
        if self._failed and not self._subscribed and not self.error:
            self.error = f'recorded none of its topics ({getattr(self, "_failure", "")})'
            print(f'[{NODE_NAME}] error: {self.error}', file=sys.stderr, flush=True)
        return 1 if (self.error or result.errors) else 0


def _usage(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog=NODE_NAME, formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Record the IPMC motor topics to a rosbag2 MCAP bag. ROS parameters: '
                    '--ros-args -p name:=value or --params-file FILE.',
        epilog=params_help(NODE_NAME, SPECS))
    return parser.parse_args(argv)


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``recorder_node`` console script."""
    argv = sys.argv if args is None else args
    # Own SIGINT/SIGTERM handlers: the context must outlive the signal so that the messages
    # still in flight are drained and the bag is finished cleanly. Until the node exists a
    # signal only sets the stop flag (the console script set it before its imports).
    signals.install()
    try:
        _usage(rclpy.utilities.remove_ros_args(argv)[1:])
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:      # rcl: bad --ros-args, a missing --params-file
        print(f'[{NODE_NAME}] error: {exc}'.strip(), file=sys.stderr)
        return 2
    node = None
    status = 0
    try:
        node = RecorderNode()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, node.request_stop)
        if signals.stopped():        # asked for while it started: an empty bag, closed
            node.request_stop()
        node.run()
    except KeyboardInterrupt:
        pass
    except ExternalShutdownException:
        pass
    except (BagError, StartupError, ParameterException) as exc:
        print(f'[{NODE_NAME}] error: {exc}', file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            status = node.finish() or status
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
