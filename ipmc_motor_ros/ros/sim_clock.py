"""sim_node's time on the graph: the stamps and ``/clock``.

``real_time_factor`` 1 follows the wall clock: stamps are ROS time now and no ``/clock``
is advertised (an advertised /clock that never publishes leaves a use_sim_time node
waiting). Any other factor stamps with the simulated time and publishes ``/clock`` once
per tick while active, and at 10 Hz while the time stands still (paused, held, stopped).
Another node publishing /clock at the same time is named once (two time bases).
"""

from __future__ import annotations

import math
from typing import Any

from rosgraph_msgs.msg import Clock as ClockMsg

from . import conversions as conv
from .qos import STATE

#: How often /clock is repeated while the simulated time stands still (s, wall).
STILL_PERIOD_S = 0.1


class SimClock:
    """The /clock publisher of ``node`` and the stamps of its messages."""

    def __init__(self, node: Any) -> None:
        self._node = node
        self.publisher: Any = None        # advertised only while it is published
        self.wall_driven = True
        self._still = -math.inf
        self._rivals_logged: set[str] = set()

    def advertise(self, wall_driven: bool, active: bool) -> None:
        """Have a /clock publisher exactly when active and not on the wall clock."""
        self.wall_driven = wall_driven
        want = not wall_driven and active
        if want and self.publisher is None:
            self.publisher = self._node.create_publisher(ClockMsg, '/clock', STATE)
        elif not want and self.publisher is not None:
            self._node.destroy_publisher(self.publisher)
            self.publisher = None

    def stamp(self, sim_time_s: float) -> Any:
        """Return the stamp of a message of this tick."""
        if self.wall_driven:
            return self._node.get_clock().now().to_msg()
        return conv.time_msg(sim_time_s)

    def tick(self, sim_time_s: float) -> None:
        """Publish /clock for a tick (when advertised)."""
        if self.publisher is not None:
            self.publisher.publish(conv.clock_msg(sim_time_s))

    def standing_still(self, now_s: float, sim_time_s: float) -> None:
        """Publish the unchanged /clock at most every STILL_PERIOD_S (it is there)."""
        if self.publisher is not None and now_s - self._still >= STILL_PERIOD_S:
            self._still = now_s
            self.publisher.publish(conv.clock_msg(sim_time_s))

    def rivals(self) -> list[str]:
        """Return the other nodes publishing /clock while this one does; warn once each."""
        if self.publisher is None:
            return []
        node = self._node
        me = node.get_fully_qualified_name()
        others = sorted({f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                         for i in node.get_publishers_info_by_topic('/clock')} - {me})
        for name in set(others) - self._rivals_logged:
            node.get_logger().warn(
                f'{name} also publishes /clock: use_sim_time nodes see two time bases; '
                'run one motor at real_time_factor != 1 per ROS graph (or domain)')
        self._rivals_logged.update(others)
        return others
