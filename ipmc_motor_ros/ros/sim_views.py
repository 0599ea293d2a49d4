"""sim_node's views of its model for viewers: the robot description and the markers.

:class:`ModelViews` creates the latched ``robot_description`` publisher (when the node
publishes it) and the ``visualization`` MarkerArray publisher. It publishes the URDF at the
start and for each model loaded anew, and the markers at ``visualization_rate`` (0: never)
in the detail ``visualization_full_mesh`` asks for. A marker message that cannot be made is
logged, and never stops the physics: the markers are a viewer's aid.
"""

from __future__ import annotations

import math
from typing import Any

from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from .markers import MotorMarkers
from .qos import LATCHED, MARKERS
from .urdf import robot_description


class ModelViews:
    """The robot_description and visualization publishers of a sim node."""

    def __init__(self, node: Any, publish_description: bool) -> None:
        self._log = node.get_logger()
        self._vis = node.create_publisher(MarkerArray, 'visualization', MARKERS)
        self._desc = (node.create_publisher(String, 'robot_description', LATCHED)
                      if publish_description else None)
        self.markers: MotorMarkers | None = None
        self._period_s = math.inf
        self._last_s = -math.inf

    def apply(self, s: Any) -> None:
        """Take the visualisation settings of ``s`` (a SimSettings)."""
        self._period_s = (1.0 / s.visualization_rate_hz if s.visualization_rate_hz > 0
                          else math.inf)
        if self.markers is None or self.markers.full_mesh != s.visualization_full_mesh:
            self.markers = MotorMarkers(s.visualization_full_mesh,
                                        s.frame_id or f'{s.joint_prefix}motor')

    @property
    def frame_id(self) -> str:
        """Return the frame of the markers (``frame_id``, else ``<joint_prefix>motor``)."""
        assert self.markers is not None            # (set by apply, at the build)
        return self.markers.frame_id

    def describe(self, config: Any, prefix: str) -> None:
        """Publish the URDF of ``config`` (``prefix`` on its names), if the node does."""
        if self._desc is not None:
            self._desc.publish(String(data=robot_description(config, prefix=prefix)))

    def publish(self, now_s: float, sim: Any, stamp: Any) -> None:
        """Publish ``sim``'s markers stamped ``stamp`` if one period has passed since the last."""
        if now_s - self._last_s < self._period_s or self.markers is None:
            return
        self._last_s = now_s
        try:
            self._vis.publish(self.markers.message(sim, stamp))
        except Exception as exc:  # noqa: BLE001  (never let a viewer's aid stop the physics)
            self._log.error(f'markers not published: {exc}', throttle_duration_sec=5.0)
