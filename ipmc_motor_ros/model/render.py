"""Triangle meshes of the motor for drawing (RViz markers, plots): strips and rotor.

The strips are the reduced model's FEM surface placed with the kinematics of the contact
model (:mod:`.kinematics`): each surface vertex sits at its station's mid-line point, offset
along the deformed strip normal by its own lateral position and elastic deflection, so the
drawn strip is the one the contact sees.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .motor import MotorSimulator
    from .motor_config import MotorConfig

#: Segments of the hub circle in :func:`rotor_triangles`.
HUB_SEGMENTS = 24

#: Colours (RGBA, 0-1) of the drawn motor, in RViz markers and the live view alike.
ROTOR_COLOR = (0.55, 0.57, 0.62, 1.0)
STRIP_COLOR = (0.85, 0.65, 0.13, 1.0)
CONTACT_COLOR = (0.9, 0.1, 0.1, 1.0)        # a strip that pushes
ARROW_COLOR = (0.1, 0.35, 0.95, 1.0)        # a contact force

#: Drawn width of a strip mid-line (m; the 180 um strip would be invisible at motor scale).
STRIP_LINE_WIDTH_M = 5e-4
#: Drawn shaft diameter of a contact force arrow (m); the head is twice as wide.
ARROW_SHAFT_M = 2e-4
#: Part of a drawn contact force arrow's length that is its head.
ARROW_HEAD_FRACTION = 0.3
#: Drawn length of a contact force arrow per newton (0.15 mN, a push of the paper motor at
#: 1 V: a 3 mm arrow) ...
ARROW_M_PER_N = 20.0
#: ... and at most (m): a stronger force is drawn this long (paper_literal's pushes reach
#: 22 mN).
ARROW_MAX_M = 0.015
#: Height of the arrows above the rotor's top face (m): in the mid-plane the rotor hides
#: them.
ARROW_LIFT_M = 2e-4


def contact_arrows(sim: 'MotorSimulator') -> np.ndarray:
    """Return each contact's force ON THE ROTOR as a drawn arrow: rows (x0, y0, z0, x1, y1, z1).

    Tail to tip in the motor frame (m): the tip at the contact point, lifted above the
    rotor's top face (half its thickness and ``ARROW_LIFT_M``), the arrow along the force
    the strip exerts (minus :class:`.motor.Contact`'s force on the strip),
    ``ARROW_M_PER_N`` long per newton and at most ``ARROW_MAX_M``.
    """
    contacts = sim.contacts()
    z = 0.5 * sim.config.rotor.thickness_m + ARROW_LIFT_M
    out = np.zeros((len(contacts), 6))
    for i, c in enumerate(contacts):
        f = -np.asarray(c.force_n, dtype=float)
        size = float(np.hypot(f[0], f[1]))
        length = min(ARROW_M_PER_N * size, ARROW_MAX_M)
        tip = np.asarray(c.point_m, dtype=float)
        tail = tip - (length / size) * f if size > 0.0 else tip
        out[i] = (tail[0], tail[1], z, tip[0], tip[1], z)
    return out


def strip_triangles(sim: 'MotorSimulator') -> list[np.ndarray]:
    """Return per actuator the deformed strip surface as (T, 3, 3) triangles (motor frame)."""
    sm = sim.strip_model
    ref = sm.surface_vertices(np.zeros(sm.n_state))
    faces = np.asarray(sm.surface_faces)
    tri = np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]]) \
        if faces.shape[1] == 4 else faces
    length = sim.config.actuator.geometry.length_m
    xs, inverse = np.unique(np.clip(np.round(ref[:, 0], 12), 0.0, length), return_inverse=True)
    shape = sim.shape_at(xs)
    rows = sm.midline_rows(xs)
    q = sim.modal_coordinates
    out = []
    pos, nu, _ = sim.midlines_at(shape)
    state = np.zeros(sm.n_state)
    for k in range(sim.n_actuators):
        state[:sm.n_dofs] = q[k]
        verts = sm.surface_vertices(state)        # strip frame, linear FEM displacement
        # each vertex: its station's mid-line point, offset along the strip normal by its
        # own lateral position relative to the mid-line
        offset = verts[:, 2] - rows[inverse] @ q[k]
        pts = pos[k][inverse] + offset[:, None] * nu[k][inverse]
        out.append(np.column_stack([pts, verts[:, 1]])[tri])
    return out


def rotor_triangles(config: 'MotorConfig') -> np.ndarray:
    """Return the rotor (hub and teeth) as (T, 3, 3) triangles in the ROTOR frame."""
    r = config.rotor
    z0, z1 = -0.5 * r.thickness_m, 0.5 * r.thickness_m
    tris = []

    def quad(a: Any, b: Any, c: Any, d: Any) -> None:
        tris.append((a, b, c))
        tris.append((a, c, d))

    ang = np.linspace(0, 2 * np.pi, HUB_SEGMENTS + 1)
    for a0, a1 in zip(ang[:-1], ang[1:]):
        for rad in (r.inner_radius_m, r.outer_radius_m):
            p0 = (rad * math.cos(a0), rad * math.sin(a0))
            p1 = (rad * math.cos(a1), rad * math.sin(a1))
            quad((*p0, z0), (*p1, z0), (*p1, z1), (*p0, z1))
        for z in (z0, z1):
            i0 = (r.inner_radius_m * math.cos(a0), r.inner_radius_m * math.sin(a0), z)
            i1 = (r.inner_radius_m * math.cos(a1), r.inner_radius_m * math.sin(a1), z)
            o0 = (r.outer_radius_m * math.cos(a0), r.outer_radius_m * math.sin(a0), z)
            o1 = (r.outer_radius_m * math.cos(a1), r.outer_radius_m * math.sin(a1), z)
            quad(i0, o0, o1, i1)
    half = 0.5 * r.tooth_length_m
    psi0 = config.rotor_dynamics.initial_angle_rad
    for j in range(r.n_teeth):
        psi = psi0 + 2 * math.pi * j / r.n_teeth
        u = np.array([math.cos(psi), math.sin(psi)])
        t = np.array([-math.sin(psi), math.cos(psi)])
        corners = [u * r.outer_radius_m * 0.98 - t * half, u * r.tooth_tip_radius_m - t * half,
                   u * r.tooth_tip_radius_m + t * half, u * r.outer_radius_m * 0.98 + t * half]
        lo = [(*c, z0) for c in corners]
        hi = [(*c, z1) for c in corners]
        quad(*lo)
        quad(*hi)
        for i in range(4):
            quad(lo[i], lo[(i + 1) % 4], hi[(i + 1) % 4], hi[i])
    return np.asarray(tris, dtype=np.float64)
