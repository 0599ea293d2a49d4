"""The live view's 3D scene: the motor as a foxglove.SceneUpdate (imports ``foxglove``).

The same drawing as sim_node's MarkerArray (:mod:`..model.render` gives the shapes and
colours): the rotor (hub and teeth) turned by its angle, each strip's deformed FEM
mid-line (red while it pushes) and an arrow per contact force on the rotor. Entities keep
their ids, so each update replaces the last; the rotor's mesh is built once per model.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    LinePrimitive,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    TriangleListPrimitive,
    Vector3,
)

from ..model.render import (
    ARROW_COLOR,
    ARROW_HEAD_FRACTION,
    ARROW_SHAFT_M,
    CONTACT_COLOR,
    ROTOR_COLOR,
    STRIP_COLOR,
    STRIP_LINE_WIDTH_M,
    contact_arrows,
)


def _color(rgba: tuple[float, ...]) -> Color:
    r, g, b, a = rgba
    return Color(r=r, g=g, b=b, a=a)


def _yaw_pose(x: float, y: float, z: float, yaw_rad: float) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw_rad),
                                       w=math.cos(0.5 * yaw_rad)))


def _points(xyz: np.ndarray) -> list[Point3]:
    return [Point3(x=x, y=y, z=z) for x, y, z in np.asarray(xyz, float).reshape(-1, 3).tolist()]


class SceneBuilder:
    """Build the SceneUpdate of a MotorSimulator's state in ``frame_id``."""

    def __init__(self, frame_id: str = 'motor'):
        self.frame_id = frame_id
        self._rotor_of: Any = None
        self._rotor_points: list[Point3] = []

    def update(self, sim: Any, stamp_s: float) -> SceneUpdate:
        """Return the scene of ``sim``'s current state, stamped ``stamp_s`` (s)."""
        if self._rotor_of is not sim:            # a reloaded model: its own rotor
            self._rotor_points = _points(sim.rotor_triangles())
            self._rotor_of = sim
        st = sim.state
        stamp = Timestamp.from_epoch_secs(max(0.0, float(stamp_s)))
        forces = np.asarray(st.contact_force_n, dtype=float).reshape(-1)
        rotor = SceneEntity(
            timestamp=stamp, frame_id=self.frame_id, id='rotor',
            triangles=[TriangleListPrimitive(
                pose=_yaw_pose(0.0, 0.0, 0.0, float(st.rotor_angle_rad)),
                points=self._rotor_points, color=_color(ROTOR_COLOR))])
        strips = SceneEntity(
            timestamp=stamp, frame_id=self.frame_id, id='strips',
            lines=[LinePrimitive(points=_points(line), thickness=STRIP_LINE_WIDTH_M,
                                 color=_color(CONTACT_COLOR if forces[k] > 0.0
                                              else STRIP_COLOR),
                                 pose=_yaw_pose(0.0, 0.0, 0.0, 0.0))
                   for k, line in enumerate(sim.strip_centerlines())])
        arrows = []
        for row in contact_arrows(sim):
            dx, dy = row[3] - row[0], row[4] - row[1]
            length = float(np.hypot(dx, dy))
            arrows.append(ArrowPrimitive(
                pose=_yaw_pose(row[0], row[1], row[2], math.atan2(dy, dx)),
                shaft_length=(1.0 - ARROW_HEAD_FRACTION) * length,
                shaft_diameter=ARROW_SHAFT_M, head_length=ARROW_HEAD_FRACTION * length,
                head_diameter=2 * ARROW_SHAFT_M,
                color=_color(ARROW_COLOR)))
        contacts = SceneEntity(timestamp=stamp, frame_id=self.frame_id, id='contacts',
                               arrows=arrows)
        return SceneUpdate(entities=[rotor, strips, contacts])
