"""replay_node: publish a recorded bag onto the ROS graph with its original timing and QoS.

Works on bags from the recorder, rosbag2 and rosbags (any rosbag2 MCAP bag whose message
types are installed). Messages go out as the recorded CDR bytes in log-time order, spaced as
recorded (divided by ``rate``), each topic with the reliability/durability it was offered
with. ``/clock``: a recorded ``/clock`` topic is replayed as it is; a bag without one gets a
generated ``/clock`` carrying the bag's log time at ``clock_rate`` Hz (``publish_clock``).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from typing import Any, Callable, Iterator

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from ..bag.errors import BagError
from ..bag.reader import BagReader
from ..ros import signals
from ..ros.bag_qos import (
    dict_to_qos,
    import_message,
)
from ..ros.params import StartupError, declare_read_only, params_help
from ..settings.replay import ReplaySettings

NODE_NAME = 'replay_node'

#: The parameters (all read-only; defaults in config/replay_node.yaml).
SPECS = ReplaySettings.specs()
CLOCK_TOPIC = '/clock'


class ReplayNode(Node):
    """Replay a bag; call :meth:`run` (returns when done, or on shutdown)."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)

        s = self.settings = declare_read_only(self, ReplaySettings)
        bag, topics = s.bag, list(s.topics)
        self.rate, self.loop, self.start_offset = s.rate, s.loop, s.start_offset_s
        self.publish_clock, self.clock_rate = s.publish_clock, s.clock_rate_hz
        self.delay, self.wait_for_matched = s.delay_s, s.wait_for_matched_s

        if not bag:
            raise BagError('parameter bag is required (-p bag:=PATH)')
        self.reader = BagReader(bag)
        wanted = [t if t.startswith('/') else '/' + t for t in topics if t]
        unknown = [t for t in wanted if t not in self.reader.topics]
        if unknown:
            raise BagError(f'topics not in the bag: {", ".join(unknown)} '
                           f'(it has {", ".join(sorted(self.reader.topics))})')
        self.remaps = s.remaps
        selected = wanted or sorted(self.reader.topics)
        self.publishers_by_topic = {}
        for topic in selected:
            info = self.reader.topics[topic]
            try:
                cls = import_message(info.msgtype)
            except BagError as exc:
                self.get_logger().warning(f'not replaying {topic}: {exc}')
                continue
            qos = dict_to_qos(info.qos_profiles[0] if info.qos_profiles else None)
            name = self.remaps.get(topic, topic)
            self.publishers_by_topic[topic] = self.create_publisher(cls, name, qos)
        if not self.publishers_by_topic:
            raise BagError(f'{bag}: nothing to replay')
        self.topics = list(self.publishers_by_topic)
        self.clock_pub = None
        # only a bag without /clock gets a generated one: a recorded /clock left out by
        # ``topics`` is not replaced by log time (another time base than its stamps)
        if self.publish_clock and CLOCK_TOPIC not in self.reader.topics \
                and CLOCK_TOPIC not in self.remaps.values():
            from rosgraph_msgs.msg import Clock

            self._clock_cls = Clock
            self.clock_pub = self.create_publisher(
                Clock, CLOCK_TOPIC, QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                                               reliability=ReliabilityPolicy.RELIABLE,
                                               durability=DurabilityPolicy.VOLATILE))
        self.published = 0
        self.stop_requested = False      # set by SIGINT/SIGTERM (see _signals_stop)
        self.get_logger().info(
            f'replaying {bag}: {len(self.topics)} topics, {self.reader.duration_s:.2f} s '
            f'at rate {self.rate}' + (' (loop)' if self.loop else ''))

    def _send_clock(self, bag_ns: int) -> None:
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def _wait_matched(self, executor) -> None:
        deadline = time.monotonic() + self.wait_for_matched
        pubs = list(self.publishers_by_topic.values()) + (
            [self.clock_pub] if self.clock_pub else [])
        while time.monotonic() < deadline and self.context.ok() and not self.stop_requested:
            if all(p.get_subscription_count() > 0 for p in pubs):
                return
            executor.spin_once(timeout_sec=0.02)

    def _sleep_until(self, target: float, t0: float, b0: int, executor) -> bool:
        """Wait (publishing the generated clock) until ``target``; False on shutdown."""
        period = 1.0 / self.clock_rate
        while self.context.ok() and not self.stop_requested:
            now = time.monotonic()
            if self.clock_pub is not None and now >= self._clock_due:
                self._send_clock(b0 + (now - t0) * self.rate * 1e9)
                self._clock_due = max(self._clock_due + period, now)
            if now >= target:
                return True
            if now - self._last_spin > 0.1:
                self._last_spin = now
                executor.spin_once(timeout_sec=0.0)
            wake = min(target, self._clock_due) if self.clock_pub else target
            time.sleep(max(0.0, min(wake - time.monotonic(), 0.05)))
        return False

    def run(self, executor=None) -> int:
        """Publish the bag (again and again with ``loop``); return the messages published."""
        executor = executor or SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        self._last_spin = 0.0
        try:
            if self.wait_for_matched > 0:
                self._wait_matched(executor)
            end = time.monotonic() + self.delay
            while time.monotonic() < end and self.context.ok() and not self.stop_requested:
                executor.spin_once(timeout_sec=0.02)
            start_ns = self.reader.start_ns + int(self.start_offset * 1e9)
            while self.context.ok() and not self.stop_requested:
                t0 = time.monotonic()
                self._clock_due = t0
                b0 = start_ns
                for msg in self.reader.messages(self.topics, start_ns=start_ns):
                    target = t0 + (msg.log_time - b0) / 1e9 / self.rate
                    if not self._sleep_until(target, t0, b0, executor):
                        break
                    self.publishers_by_topic[msg.topic].publish(msg.data)
                    self.published += 1
                if not self.loop:
                    break
            # (also when stopped: what was published reaches its reliable subscribers)
            self._flush()
        except ExternalShutdownException:
            pass
        finally:
            executor.remove_node(self)
        return self.published

    def _flush(self, timeout: float = 2.0) -> None:
        """Wait (bounded) until reliable subscribers acknowledged everything published."""
        from rclpy.duration import Duration

        deadline = time.monotonic() + timeout
        for pub in self.publishers_by_topic.values():
            left = deadline - time.monotonic()
            if left <= 0 or not self.context.ok():
                return
            pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        self.reader.close()
        super().destroy_node()


@contextlib.contextmanager
def _signals_stop(get_node: Callable[[], 'ReplayNode | None']) -> Iterator[None]:
    """SIGINT/SIGTERM ask the replay to stop between two messages (never mid-publish).

    So the printed count is exactly what was published. rclpy's own handlers are off
    (``rclpy.init(..., signal_handler_options=SignalHandlerOptions.NO)``).
    """
    def handler(signum: int, frame: Any) -> None:
        signals.STOP.append(signum)
        node = get_node()
        if node is not None:      # (still starting: the flag, read once the node exists)
            node.stop_requested = True

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def main(args: list[str] | None = None) -> int:
    """Entry point of the ``replay_node`` console script."""
    argv = sys.argv if args is None else args
    signals.install()                # (a signal while it starts: the flag, never a raise)
    parser = argparse.ArgumentParser(
        prog=NODE_NAME, formatter_class=argparse.RawDescriptionHelpFormatter,
        description='Replay a rosbag2 MCAP bag with its original timing and QoS. ROS '
                    'parameters: --ros-args -p name:=value or --params-file FILE.',
        epilog=params_help(NODE_NAME, SPECS))
    try:
        parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:      # rcl: bad --ros-args, a missing --params-file
        print(f'[{NODE_NAME}] error: {exc}'.strip(), file=sys.stderr)
        return 2
    node = None
    status = 0
    try:
        with _signals_stop(lambda: node):
            node = ReplayNode()
            node.stop_requested = signals.stopped()
            count = node.run()
        print(f'[{NODE_NAME}] published {count} messages', file=sys.stderr)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (BagError, StartupError, ParameterException) as exc:
        print(f'[{NODE_NAME}] error: {exc}', file=sys.stderr)
        status = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
