"""sim_node's MarkerArray: the rotor and the strips of a MotorSimulator, as RViz markers.

Two levels of detail: by default the rotor's top faces (built once per model) and the
strips' FEM mid-lines as lines (about 1 ms a message); ``full_mesh`` every surface
triangle of both (about 25 ms a message, for 3D viewers). Both with an arrow per contact
force on the rotor.
"""

from __future__ import annotations

from typing import Any

from ..model.render import STRIP_LINE_WIDTH_M, contact_arrows
from . import conversions as conv


class MotorMarkers:
    """Build the motor's MarkerArray from a simulator; caches the rotor's points."""

    def __init__(self, full_mesh: bool, frame_id: str):
        self.full_mesh = bool(full_mesh)
        self.frame_id = frame_id
        self._rotor_points: Any = None
        self._rotor_of: Any = None
        self._n_arrows = 0               # contact arrows in the last message

    def message(self, sim: Any, stamp: Any) -> Any:
        """Return the MarkerArray of ``sim``'s current state, stamped ``stamp``."""
        if self._rotor_points is None or self._rotor_of is not sim:
            tri = sim.rotor_triangles()
            self._rotor_points = conv.points_from_triangles(
                tri if self.full_mesh else conv.top_face_triangles(tri))
            self._rotor_of = sim           # a reloaded model gets its own rotor
        if self.full_mesh:
            strips = [conv.points_from_triangles(t) for t in sim.strip_triangles()]
            width = None
        else:
            strips = [conv.points_from_polyline(line) for line in sim.strip_centerlines()]
            width = STRIP_LINE_WIDTH_M
        state = sim.state
        arrows = contact_arrows(sim)
        msg = conv.motor_markers(self._rotor_points, state.rotor_angle_rad, strips,
                                 state.contact_force_n, stamp, self.frame_id,
                                 strip_line_width_m=width, arrows=arrows,
                                 arrows_before=self._n_arrows)
        self._n_arrows = len(arrows)
        return msg
