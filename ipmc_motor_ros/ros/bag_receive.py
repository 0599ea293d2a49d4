"""recorder_node's receive path: raw subscriptions drained without an executor.

The recorder's subscriptions belong to :class:`NotByExecutor` (no executor runs them):
its loop waits on them in one wait set and :func:`drain` takes every waiting message
(``take_message`` with its message info, which the events executor does not deliver) and
writes its wire bytes with log time = receive time, or under ``use_sim_time`` the graph's
time (``log_time.py``), and publish time = source time. :func:`candidates` picks the
topics discovery subscribes to.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Iterable, Mapping, Sequence

from rclpy.callback_groups import CallbackGroup
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg

from .log_time import LogTimes

#: Never recorded by all_topics.
SKIP_ALWAYS = ('/rosout', '/parameter_events')


class NotByExecutor(CallbackGroup):
    """A callback group no executor runs: the recorder drains these subscriptions itself."""

    def can_execute(self, entity: Any) -> bool:
        """Return False: no executor runs these."""
        return False

    def beginning_execution(self, entity: Any) -> bool:
        """Return False: nothing begins."""
        return False

    def ending_execution(self, entity: Any) -> None:
        """Do nothing (nothing began)."""


def ignore(msg: Any, info: Any) -> None:  # two arguments: rclpy then hands over the message info
    """Never called (the subscriptions are drained directly)."""


def receive_time_ns(info: Mapping[str, Any]) -> int:
    """Return when a message was received: its receive time, else its source time.

    An rmw that gives no receive time (0) leaves the source time (the publisher's clock,
    the same host's or one kept in step), not the time of the drain: a drain that comes
    late would give every waiting message its own time, and under use_sim_time the clock
    of the drain.
    """
    return int(info.get('received_timestamp') or info.get('source_timestamp')
               or time.time_ns())


def clock_entry(data: bytes, info: dict[str, Any]) -> tuple[int, int]:
    """Return ``(received ns, clock ns)`` of a raw /clock message and its message info."""
    stamp = deserialize_message(data, ClockMsg).clock
    return receive_time_ns(info), stamp.sec * 1_000_000_000 + stamp.nanosec


def candidates(names_types: Mapping[str, Any], wanted: Sequence[str] | None,
               known: Iterable[str]) -> list[str]:
    """Return the topics to subscribe to now: ``wanted`` (None: all) with a type, not known.

    All topics leave out ``SKIP_ALWAYS`` and hidden ones (a name part starting with ``_``).
    """
    known = set(known)
    if wanted is None:
        found = [t for t in names_types if t not in SKIP_ALWAYS
                 and not any(part.startswith('_') for part in t.split('/'))]
    else:
        found = [t for t in wanted if t in names_types]
    return [t for t in found if t not in known]


def drain(subs: Sequence[tuple[Any, int]], timing: Any, sim_time: bool, times: LogTimes,
          write: Callable[..., Any], node_clock_ns: Callable[[], int],
          newest: dict[int, int] | None = None, counts: dict[int, int] | None = None) -> int:
    """Take and write every message waiting on ``subs``; return the count.

    ``subs``: ``(subscription, topic id)``, /clock first; ``timing``: the recorder's own
    /clock subscription under use_sim_time (or None); ``newest``, when given: each topic
    id's latest source time taken (ns: when its publisher sent it), and ``counts``, how
    many messages of each were taken, updated.
    """
    taken = 0
    times.begin()
    if timing is not None:
        handle = timing.handle
        with handle:
            while (got := handle.take_message(ClockMsg, True)) is not None:
                times.add_clock(*clock_entry(*got))
    for sub, tid in subs:          # (/clock first: _subscribe puts it there)
        handle = sub.handle
        msg_type = sub.msg_type
        is_clock = sim_time and sub.topic_name == '/clock'
        with handle:
            while True:
                got = handle.take_message(msg_type, True)
                if got is None:
                    break
                data, info = got
                received = receive_time_ns(info)
                if is_clock:
                    entry = clock_entry(data, info)
                    times.add_clock(*entry)
                    log_time = entry[1]
                elif sim_time:
                    log_time = times.of(received, node_clock_ns)
                else:
                    log_time = received
                sent = info.get('source_timestamp') or 0
                seq = (info.get('publication_sequence_number') or 0) & 0xFFFFFFFF
                write(tid, data, log_time, sent or log_time, seq)
                taken += 1
                if newest is not None and sent > newest.get(tid, 0):
                    newest[tid] = sent
                if counts is not None:
                    counts[tid] = counts.get(tid, 0) + 1
        if is_clock:                    # (both clock streams, in the order received)
            times.sort()
    times.end()
    return taken


def caught_up(tids: Iterable[int], stop_ns: int, newest: Mapping[int, int],
              silent_s: Mapping[int, float], quiet_s: float,
              single: Iterable[int] = ()) -> bool:
    """Return whether every topic's messages sent before ``stop_ns`` are taken.

    A reader delivers each writer's messages in order, so from a topic of one writer
    (``single``) a message *sent* at or after the stop (its source time, ns) comes after
    everything it sent before; a topic silent for ``quiet_s`` has nothing in flight. A
    topic of several writers is judged by its silence alone (rclpy does not say which
    writer sent a message). Across hosts the boundary moves by the clocks' offset.
    """
    one = set(single)
    return all(t in one and newest.get(t, 0) >= stop_ns or silent_s.get(t, 0.0) >= quiet_s
               for t in tids)
