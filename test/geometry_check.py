"""Independent geometry for the contact tests: strips as polylines, the rotor as polygons.

Written apart from ``model/contact.py`` (no import of it): the rotor outline is rebuilt from
the motor config (hub circle, rectangular radial teeth turned by the rotor angle), the
strips come from the public ``MotorSimulator.strip_centerlines`` and the half-thickness,
and the penetration is the half-thickness less the distance between the two, measured
both ways: every polyline point against the polygons, and every tooth corner against
every polyline segment.
"""

from __future__ import annotations

import math

import numpy as np


def teeth_polygons(config, rotor_angle_rad: float) -> list[np.ndarray]:
    """Return each tooth as a (4, 2) polygon (counter-clockwise) in the motor frame."""
    r = config.rotor
    half = 0.5 * r.tooth_length_m
    out = []
    for j in range(r.n_teeth):
        psi = rotor_angle_rad + config.rotor_dynamics.initial_angle_rad \
            + 2.0 * math.pi * j / r.n_teeth
        u = np.array([math.cos(psi), math.sin(psi)])
        t = np.array([-math.sin(psi), math.cos(psi)])
        out.append(np.array([-half * t, r.tooth_tip_radius_m * u - half * t,
                             r.tooth_tip_radius_m * u + half * t, half * t]))
    return out


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 2) to the segment a-b."""
    d = b - a
    t = np.clip(((points - a) @ d) / (d @ d), 0.0, 1.0)
    return np.hypot(*(points - (a + t[:, None] * d)).T)


def _inside_convex(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Whether each point lies inside a counter-clockwise convex polygon."""
    inside = np.ones(len(points), dtype=bool)
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        cross = (b[0] - a[0]) * (points[:, 1] - a[1]) - (b[1] - a[1]) * (points[:, 0] - a[0])
        inside &= cross >= 0.0
    return inside


def signed_distance(points: np.ndarray, config, rotor_angle_rad: float) -> np.ndarray:
    """Signed distance (m) of points (n, 2) to the rotor (hub disc and teeth): < 0 inside."""
    best = np.hypot(points[:, 0], points[:, 1]) - config.rotor.outer_radius_m
    for poly in teeth_polygons(config, rotor_angle_rad):
        edges = np.min([_segment_distance(points, poly[i], poly[(i + 1) % 4])
                        for i in range(4)], axis=0)
        sd = np.where(_inside_convex(points, poly), -edges, edges)
        best = np.minimum(best, sd)
    return best


def deepest_penetration(sim, n_points: int = 600) -> float:
    """Deepest penetration (m, >= 0) of any strip into the rotor in the simulator's state."""
    lines = sim.strip_centerlines(n_points)[:, :, :2]
    hh = 0.5 * sim.config.actuator.geometry.thickness_m
    phi = sim.state.rotor_angle_rad
    deepest = 0.0
    corners = [p[1:3] for p in teeth_polygons(sim.config, phi)]
    for line in lines:
        near = np.hypot(line[:, 0], line[:, 1]) < sim.config.rotor.tooth_tip_radius_m + 0.01
        if not np.any(near):
            continue
        deepest = max(deepest, float(np.max(hh - signed_distance(line, sim.config, phi))))
        for pair in corners:
            for c in pair:
                d = np.min(_segment_distance_many(line, c))
                deepest = max(deepest, hh - d)
    return deepest


def _segment_distance_many(line: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance of the point c to every segment of a polyline."""
    a = line[:-1]
    d = line[1:] - a
    t = np.clip(np.einsum('ij,ij->i', c - a, d) / np.einsum('ij,ij->i', d, d), 0.0, 1.0)
    return np.hypot(*(c - (a + t[:, None] * d)).T)


def _vertex_to_polyline(points: np.ndarray, line: np.ndarray) -> float:
    """Least distance of any of ``points`` to the polyline ``line`` (both (n, 2))."""
    from scipy.spatial import cKDTree

    _, idx = cKDTree(line).query(points, k=2)
    best = np.inf
    for col in range(idx.shape[1]):
        for shift in (-1, 0):                       # the segments either side of the vertex
            i = np.clip(idx[:, col] + shift, 0, len(line) - 2)
            a, d = line[i], line[i + 1] - line[i]
            t = np.clip(np.einsum('ij,ij->i', points - a, d) / np.einsum('ij,ij->i', d, d),
                        0.0, 1.0)
            best = min(best, float(np.min(np.hypot(*(points - (a + t[:, None] * d)).T))))
    return best


def strip_clearance(sim, n_points: int = 501) -> float:
    """Least clearance (m) between any two strips; negative where they overlap.

    The least distance of their mid-lines (polylines of ``n_points``; the least distance
    of two polylines is at a vertex of one of them) less their thickness. A chord of the
    mid-line strays from it by at most kappa h^2 / 8: at 501 points on a 20 mm strip bent
    to a 5 mm radius, 0.04 um, far below the 1 um the tests judge.
    """
    lines = sim.strip_centerlines(n_points)[:, :, :2]
    thick = sim.config.actuator.geometry.thickness_m
    least = np.inf
    for k in range(len(lines)):
        for j in range(k + 1, len(lines)):
            lo = np.maximum(lines[k].min(axis=0), lines[j].min(axis=0)) - thick - 1e-3
            hi = np.minimum(lines[k].max(axis=0), lines[j].max(axis=0)) + thick + 1e-3
            if np.any(lo > hi):
                continue                            # the bounding boxes are 1 mm apart
            d = min(_vertex_to_polyline(lines[k], lines[j]),
                    _vertex_to_polyline(lines[j], lines[k]))
            least = min(least, d - thick)
    return least


def deepest_strip_overlap(sim, n_points: int = 501) -> float:
    """Deepest overlap (m, >= 0) of any two strips (:func:`strip_clearance`)."""
    return max(0.0, -strip_clearance(sim, n_points))


def largest_stretch(sim, n_points: int = 2001) -> float:
    """Largest |polyline length - L| (m) of any strip's mid-line (``n_points`` points)."""
    lines = sim.strip_centerlines(n_points)[:, :, :2]
    arc = np.sum(np.hypot(*np.moveaxis(np.diff(lines, axis=1), -1, 0)), axis=1)
    return float(np.max(np.abs(arc - sim.config.actuator.geometry.length_m)))


def self_clearance(sim, apart_m: float, n_points: int = 371) -> float:
    """Return the least distance (m) of two points of one strip far apart along it.

    Over every strip, the points of its mid-line polyline ``apart_m`` or more apart in
    arc length. A strip touches itself where this falls to its thickness: its faces meet.
    A strip whose tangent turns less than 90 deg in all gives a lower bound instead
    (apart_m cos(turn / 2), at least 0.7 apart_m): it cannot come near itself.
    """
    lines = sim.strip_centerlines(n_points)[:, :, :2]
    least = np.inf
    for line in lines:
        step = np.diff(line, axis=0)
        turn = np.unwrap(np.arctan2(step[:, 1], step[:, 0]))
        spread = float(turn.max() - turn.min())
        if spread < 0.5 * np.pi:
            # every tangent within spread of the others: along their mean direction the
            # strip advances at least cos(spread / 2) per length, so two of its points
            # apart_m apart along it are at least apart_m cos(spread / 2) apart: a bound
            # of the least distance, and no less than it (the test asks only which side
            # of the thickness it is)
            least = min(least, apart_m * float(np.cos(0.5 * spread)))
            continue
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*step.T))])
        far = np.abs(arc[:, None] - arc[None, :]) >= apart_m
        if far.any():
            d = np.hypot(*(line[:, None, :] - line[None, :, :]).transpose(2, 0, 1))
            least = min(least, float(d[far].min()))
    return least
