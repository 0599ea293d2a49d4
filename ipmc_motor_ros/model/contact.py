"""Contact geometry: every strip station and segment against the whole rotor and each other.

The rotor, in the motor plane, is the union of its hub (a disc of radius ``r_hub``) and
``n_teeth`` rectangular radial teeth; tooth j's frame turns with the rotor at
``psi_j = phi + psi_0 + 2 pi j / n_teeth``, with ``rho`` radial and ``tau`` along the
rotation; the tooth is ``0 <= rho <= r_tip``, ``|tau| <= half`` (its part inside the hub is
hub). Its outline is both flanks, the top face ``rho = r_tip`` and the two top corners.

A strip is its mid-line polyline through the contact stations, with half its thickness
``hh`` around it (a chain of capsules). Contacts are found, within a ``margin`` of touching:

* station against shape (:func:`box_distance`, :func:`hub_distance`): the signed distance
  of the station point to each tooth and to the hub, less ``hh``; the nearest feature
  gives the normal (a flank, the top face, or a corner when the point is off both);
* tooth corner against polyline: each top corner against the nearest point of the whole
  mid-line polyline: a point between two stations (the corner pokes between them, whatever
  face region that point lies over), or a station in the corner's own region (a station
  beside a face is held by its face contact, nearer than the corner): one contact per
  strip and corner, so a station beside the corner and the segment next to it are never
  the same constraint twice.

The deepest penetration is measured there, and reported on the arcs between the stations
too (:func:`find_contacts`, ``arc_deepest``). The normal ``n`` points from the rotor into
the strip; ``t = R(+90 deg) n``; the torque
arms are ``a = (x - 0) x n`` and ``(x x t)`` about the rotor axis.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

# Contact keys: an identity stable from step to step (the solver's warm start matches them).
# A station's: ((strip * MAX_STATION_KEYS + station) * SHAPE_SLOTS + shape) * 4 + kind,
# shape the tooth or n_teeth for the hub; a corner's: CORNER_KEY_BASE +
# ((strip * SHAPE_SLOTS + tooth) * 2 + side) * 4 + kind. station_key, corner_key and
# decode_key are the only places that know the layout.
KIND_STATION, KIND_CORNER, KIND_STRIP = 0, 1, 2
MAX_STATION_KEYS = 1024
SHAPE_SLOTS = 128
#: Corner contacts' keys start here (station keys stay below it).
CORNER_KEY_BASE = 1 << 40
#: Strip-strip contacts' keys start here (corner keys stay below it).
STRIP_KEY_BASE = 1 << 50
#: Stations per chunk of a strip's polyline in the strip-strip search's bounding boxes.
CHUNK_STATIONS = 8


@njit(cache=True, inline='always')
def station_key(strip: int, station: int, shape: int) -> int:
    """Return the key of a station's contact with a tooth (``shape``) or the hub."""
    return ((strip * MAX_STATION_KEYS + station) * SHAPE_SLOTS + shape) * 4 + KIND_STATION


@njit(cache=True, inline='always')
def corner_key(strip: int, tooth: int, side: int) -> int:
    """Return the key of a tooth corner's (``side`` 0 or 1) contact with a strip."""
    return CORNER_KEY_BASE + ((strip * SHAPE_SLOTS + tooth) * 2 + side) * 4 + KIND_CORNER


class RotorOutline(NamedTuple):
    """The rotor outline and the strips' contact constants (m, rad)."""

    hub_radius_m: float
    tooth_tip_radius_m: float
    tooth_half_width_m: float
    n_teeth: int
    initial_angle_rad: float     # psi_0: tooth 0's angle at rotor angle 0
    half_thickness_m: float      # the strips'
    margin_m: float              # candidates are kept within this of touching


class Contacts(NamedTuple):
    """A list of contact candidates (:func:`find_contacts`) and their forces.

    Per candidate: strip ``c_k``, stations ``c_i`` (.., 2) and weights ``c_w`` (the contact
    point is their weighted mean on the mid-line), normal ``c_n`` (rotor to strip), the
    point on the rotor surface ``c_x``, the gap ``c_g``, an identity ``c_key`` stable from
    step to step, and the force on the strip ``c_f`` (filled by the contact solve). A
    contact with another strip has that strip in ``c_l`` (-1: the rotor), its stations and
    weights in ``c_j``, ``c_v``, the normal from it into strip ``c_k``, and in ``c_x`` the
    point on its surface (it takes ``-c_f``). Scratch: the tooth frames ``frames``
    (n_teeth, 2: cos, sin of the tooth angle), their top ``corners`` (n_teeth, 2, 2), the
    stations' ``near`` flags (within the rotor's bounding circle) and ``close``, each
    station's least gap to a tooth within reach (-inf beside the hub), the strips' chunk
    bounding ``boxes`` (N, n_chunks, 4);
    input: ``sag`` (N, n_stations, 3), how each segment's mid-line (an arc or arcs)
    departs from its chord (:func:`segment_sagitta`); output: ``arc_deepest`` (1,), the
    deepest penetration of the arcs between the stations into the rotor.
    """

    c_k: np.ndarray
    c_i: np.ndarray
    c_w: np.ndarray
    c_n: np.ndarray
    c_x: np.ndarray
    c_g: np.ndarray
    c_key: np.ndarray
    c_f: np.ndarray
    c_l: np.ndarray
    c_j: np.ndarray
    c_v: np.ndarray
    frames: np.ndarray
    corners: np.ndarray
    near: np.ndarray
    close: np.ndarray
    boxes: np.ndarray
    sag: np.ndarray
    arc_deepest: np.ndarray


def new_contacts(capacity: int, n_teeth: int, n_stations: int, n_strips: int) -> Contacts:
    """Allocate a contact list of ``capacity`` entries."""
    mc = capacity
    return Contacts(c_k=np.zeros(mc, dtype=np.int64), c_i=np.zeros((mc, 2), dtype=np.int64),
                    c_w=np.zeros((mc, 2)), c_n=np.zeros((mc, 2)), c_x=np.zeros((mc, 2)),
                    c_g=np.zeros(mc), c_key=np.zeros(mc, dtype=np.int64),
                    c_f=np.zeros((mc, 2)), c_l=np.full(mc, -1, dtype=np.int64),
                    c_j=np.zeros((mc, 2), dtype=np.int64), c_v=np.zeros((mc, 2)),
                    frames=np.zeros((n_teeth, 2)), corners=np.zeros((n_teeth, 2, 2)),
                    near=np.zeros(n_stations, dtype=np.bool_),
                    close=np.zeros(n_stations),
                    boxes=np.zeros((n_strips, max(1, -(-(n_stations - 1) // CHUNK_STATIONS)),
                                    4)),
                    sag=np.zeros((n_strips, n_stations, 3)), arc_deepest=np.zeros(1))


@njit(cache=True, inline='always')
def strip_pair_key(strip: int, other: int) -> int:
    """Return the key of the contact between two strips (``strip < other``)."""
    return STRIP_KEY_BASE + (strip * SHAPE_SLOTS + other) * 4 + KIND_STRIP


def decode_key(key: int, n_teeth: int) -> tuple[str, int]:
    """Return ``(kind, tooth)`` of a contact key.

    Kind 'tooth', 'corner', 'hub' (tooth -1) or 'strip' (another strip; tooth -1).
    """
    if key >= STRIP_KEY_BASE:
        return 'strip', -1
    if key >= CORNER_KEY_BASE:
        return 'corner', ((key - CORNER_KEY_BASE) // 8) % SHAPE_SLOTS
    shape = (key // 4) % SHAPE_SLOTS
    return ('hub', -1) if shape == n_teeth else ('tooth', shape)


@njit(cache=True)
def box_distance(rho: float, tau: float, r_tip: float, half: float
                 ) -> tuple[float, float, float]:
    """Signed distance of a point (tooth frame) to the tooth; ``(dist, n_rho, n_tau)``.

    Negative inside; the normal is the outward normal of the nearest face, or the unit
    vector from the nearest top corner to the point in a corner region.
    """
    dx_top = rho - r_tip
    dx_bot = -rho
    dy = abs(tau) - half
    sg = 1.0 if tau >= 0.0 else -1.0
    if dx_top > 0.0 and dy > 0.0:
        dist = math.hypot(dx_top, dy)
        return dist, dx_top / dist, sg * dy / dist
    if dx_bot > 0.0 and dy > 0.0:
        dist = math.hypot(dx_bot, dy)
        return dist, -dx_bot / dist, sg * dy / dist
    if dx_top >= dx_bot:
        if dx_top >= dy:
            return dx_top, 1.0, 0.0
        return dy, 0.0, sg
    if dx_bot >= dy:
        return dx_bot, -1.0, 0.0
    return dy, 0.0, sg


@njit(cache=True)
def tooth_frame(phi: float, geo: RotorOutline, j: int) -> tuple[float, float]:
    """Return ``(cos psi_j, sin psi_j)`` of tooth j at rotor angle ``phi``."""
    psi = phi + geo.initial_angle_rad + 2.0 * math.pi * j / geo.n_teeth
    return math.cos(psi), math.sin(psi)


@njit(cache=True)
def _hub_distance(px: float, py: float, r_hub: float) -> tuple[float, float, float]:
    r = math.hypot(px, py)
    if r == 0.0:
        return -r_hub, 1.0, 0.0
    return r - r_hub, px / r, py / r


@njit(cache=True)
def bounding_radius(geo: RotorOutline) -> float:
    """Radius of the circle around the rotor outline, plus ``hh`` and the margin."""
    return (math.hypot(geo.tooth_tip_radius_m, geo.tooth_half_width_m) + geo.half_thickness_m
            + geo.margin_m)


@njit(cache=True, inline='always')
def _in_tooth_frame(frames: np.ndarray, j: int, px: float, py: float, r_tip: float,
                    half: float, reach: float) -> tuple[float, float, float, float, bool]:
    """Return tooth j's cos and sin, the point in its frame and whether it is in reach.

    ``(c, s, rho, tau, within)``: ``within`` when the point lies within ``reach`` of the
    tooth's box.
    """
    c = frames[j, 0]
    s = frames[j, 1]
    rho = px * c + py * s
    tau = -px * s + py * c
    return c, s, rho, tau, not (rho > r_tip + reach or abs(tau) > half + reach)


# (one compiled loop nest: split, it would lose numba's inlining; C901 allowed)
@njit(cache=True, inline='always')
def find_contacts(pos: np.ndarray, phi: float, geo: RotorOutline, max_contacts: int,  # noqa: C901
                  out: Contacts, e_dir: np.ndarray, n_dir: np.ndarray) -> tuple[int, float]:
    """Find the contact candidates of all strips; return ``(count, deepest penetration)``.

    ``pos`` is (N, n_stations, 2); the candidates go into ``out`` (:class:`Contacts`). The
    deepest penetration returned is ``max(0, -min gap)``, candidates or not, over every
    station against the faces and the hub, every tooth corner against the chords and
    every pair of strips (on their arcs): what the contacts hold. Into ``out.arc_deepest``
    the same measured on the arcs between the stations (the mid-line at a quarter, half
    and three quarters of each segment beside a face or the hub, and at a corner's
    nearest point, bulged off the chord by the mean curvature's sagitta ``out.sag[..., 2]``),
    the figure reported. More than ``max_contacts`` candidates keep the smallest gaps;
    ``max_contacts = 0`` only measures the deepest penetration. (Inlined: a compiled call
    costs a reference count on every array it is passed.)
    """
    c_k, c_i, c_w, c_n, c_x, c_g, c_key = (out.c_k, out.c_i, out.c_w, out.c_n, out.c_x,
                                           out.c_g, out.c_key)
    c_l, c_j, c_v = out.c_l, out.c_j, out.c_v
    boxes = out.boxes
    sag = out.sag
    frames = out.frames
    corners = out.corners
    near = out.near
    close = out.close
    nt = geo.n_teeth
    hh = geo.half_thickness_m
    margin = geo.margin_m
    reach = hh + margin              # beyond this from the outline nothing is recorded
    rb = bounding_radius(geo)
    rb2 = rb * rb
    r_tip = geo.tooth_tip_radius_m
    half = geo.tooth_half_width_m
    r_hub = geo.hub_radius_m
    hub2 = (r_hub + reach) ** 2
    n_act = pos.shape[0]
    n_st = pos.shape[1]
    count = 0
    deepest = 0.0
    arc_deepest = 0.0
    for j in range(nt):
        c, s = tooth_frame(phi, geo, j)
        frames[j, 0] = c
        frames[j, 1] = s
        for a in range(2):
            side = 2.0 * a - 1.0
            corners[j, a, 0] = r_tip * c - side * half * s
            corners[j, a, 1] = r_tip * s + side * half * c
    for k in range(n_act):
        any_near = False
        for i in range(n_st):
            px = pos[k, i, 0]
            py = pos[k, i, 1]
            near[i] = px * px + py * py <= rb2
            close[i] = np.inf
            if not near[i]:
                continue
            any_near = True
            if px * px + py * py <= hub2:
                close[i] = -np.inf          # (a chord can pass nearer the hub than its ends)
                dist, nx, ny = _hub_distance(px, py, r_hub)
                gap = dist - hh
                if -gap > deepest:
                    deepest = -gap
                if gap < margin:
                    count = _add(count, max_contacts, k, i, i, 1.0, 0.0, nx, ny,
                                 px - dist * nx, py - dist * ny, gap,
                                 station_key(k, i, nt),
                                 c_k, c_i, c_w, c_n, c_x, c_g, c_key, -1, 0, 0, 0.0, 0.0,
                                 c_l, c_j, c_v)
            for j in range(nt):
                c, s, rho, tau, within = _in_tooth_frame(frames, j, px, py, r_tip, half, reach)
                if not within:
                    continue
                dist, nr, nq = box_distance(rho, tau, r_tip, half)
                close[i] = min(close[i], dist - hh)
                if rho > r_tip and abs(tau) > half:
                    continue          # nearest a top corner: the corner pass holds it
                gap = dist - hh
                if -gap > deepest:
                    deepest = -gap
                if gap < margin:
                    nx = nr * c - nq * s
                    ny = nr * s + nq * c
                    count = _add(count, max_contacts, k, i, i, 1.0, 0.0, nx, ny,
                                 px - dist * nx, py - dist * ny, gap,
                                 station_key(k, i, j),
                                 c_k, c_i, c_w, c_n, c_x, c_g, c_key, -1, 0, 0, 0.0, 0.0,
                                 c_l, c_j, c_v)
        if not any_near:
            continue
        # the arcs between two stations (measured, not candidates: the contacts act at the
        # stations). Over a face the chord's gap is linear between its ends, so an arc whose
        # ends are farther from every tooth than its bulge is clear (a chord past a corner
        # is the corner pass's); beside the hub every segment is measured
        for i in range(n_st - 1):
            if min(close[i], close[i + 1]) >= abs(sag[k, i, 2]):
                continue
            for q in range(1, 4):
                t = 0.25 * q
                bx, by = _bulge(pos, k, i, t, sag, e_dir, n_dir, 2)
                px = pos[k, i, 0] + t * (pos[k, i + 1, 0] - pos[k, i, 0]) + bx
                py = pos[k, i, 1] + t * (pos[k, i + 1, 1] - pos[k, i, 1]) + by
                if px * px + py * py <= hub2:
                    arc_deepest = max(arc_deepest, hh - _hub_distance(px, py, r_hub)[0])
                for j in range(nt):
                    _c, _s, rho, tau, within = _in_tooth_frame(frames, j, px, py, r_tip, half,
                                                               reach)
                    if not within:
                        continue
                    if rho > r_tip and abs(tau) > half:
                        continue          # a corner region: the corner pass below
                    arc_deepest = max(arc_deepest,
                                      hh - box_distance(rho, tau, r_tip, half)[0])
        # each tooth top corner against the nearest point of the whole polyline (a station
        # or a point between two), when that point lies in the corner's region
        for j in range(nt):
            c = frames[j, 0]
            s = frames[j, 1]
            for a in range(2):
                cx = corners[j, a, 0]
                cy = corners[j, a, 1]
                best = np.inf
                best_i = -1
                best_t = 0.0
                for i in range(n_st - 1):
                    if not (near[i] or near[i + 1]):
                        continue
                    ax = pos[k, i, 0]
                    ay = pos[k, i, 1]
                    dx = pos[k, i + 1, 0] - ax
                    dy = pos[k, i + 1, 1] - ay
                    ll = dx * dx + dy * dy
                    ex = cx - ax
                    ey = cy - ay
                    t = 0.0 if ll == 0.0 else min(1.0, max(0.0, (ex * dx + ey * dy) / ll))
                    d2 = (ex - t * dx) ** 2 + (ey - t * dy) ** 2
                    if d2 < best:
                        best = d2
                        best_i = i
                        best_t = t
                if best_i < 0:
                    continue
                dist = math.sqrt(best)
                if dist - hh >= margin and dist - hh >= 0.0:
                    continue
                i = best_i
                t = best_t
                qx = pos[k, i, 0] + t * (pos[k, i + 1, 0] - pos[k, i, 0])
                qy = pos[k, i, 1] + t * (pos[k, i + 1, 1] - pos[k, i, 1])
                side = 2.0 * a - 1.0
                rho = qx * c + qy * s
                tau = -qx * s + qy * c
                at_station = best_t == 0.0 or best_t == 1.0
                if dist == 0.0 or (at_station and not (rho > r_tip and side * tau > half)):
                    continue              # nearest at a station beside a face: it holds it
                gap = dist - hh
                if -gap > deepest:
                    deepest = -gap
                # (on the arc there: the chord's point moved by its bulge)
                bx, by = _bulge(pos, k, i, t, sag, e_dir, n_dir, 2)
                arc_deepest = max(arc_deepest,
                                  -gap - (bx * (qx - cx) + by * (qy - cy)) / dist)
                if gap < margin:
                    count = _add(count, max_contacts, k, i, i + 1, 1.0 - t, t,
                                 (qx - cx) / dist, (qy - cy) / dist, cx, cy, gap,
                                 corner_key(k, j, a), c_k, c_i, c_w, c_n, c_x, c_g, c_key,
                                 -1, 0, 0, 0.0, 0.0, c_l, c_j, c_v)
    # strip against strip: the nearest points of each pair's polylines (their bounding
    # boxes per chunk of stations first), one contact per pair; the gap is the arcs' there
    # (the stations lie up to an element apart)
    n_ch = boxes.shape[1]
    for k in range(n_act):
        for b in range(n_ch):
            lo = b * CHUNK_STATIONS
            hi = min(lo + CHUNK_STATIONS, n_st - 1)
            x0 = pos[k, lo, 0]
            x1 = x0
            y0 = pos[k, lo, 1]
            y1 = y0
            for i in range(lo + 1, hi + 1):
                x0 = min(x0, pos[k, i, 0])
                x1 = max(x1, pos[k, i, 0])
                y0 = min(y0, pos[k, i, 1])
                y1 = max(y1, pos[k, i, 1])
            boxes[k, b, 0] = x0
            boxes[k, b, 1] = x1
            boxes[k, b, 2] = y0
            boxes[k, b, 3] = y1
    pad = 2.0 * hh + margin
    for k in range(n_act):
        for ll in range(k + 1, n_act):
            best = np.inf
            bi = -1
            bj = -1
            bt = 0.0
            bu = 0.0
            for a in range(n_ch):
                for b in range(n_ch):
                    if (boxes[k, a, 0] > boxes[ll, b, 1] + pad
                            or boxes[ll, b, 0] > boxes[k, a, 1] + pad
                            or boxes[k, a, 2] > boxes[ll, b, 3] + pad
                            or boxes[ll, b, 2] > boxes[k, a, 3] + pad):
                        continue
                    for i in range(a * CHUNK_STATIONS,
                                   min((a + 1) * CHUNK_STATIONS, n_st - 1)):
                        for j in range(b * CHUNK_STATIONS,
                                       min((b + 1) * CHUNK_STATIONS, n_st - 1)):
                            d2, t, u = segment_segment(
                                pos[k, i, 0], pos[k, i, 1], pos[k, i + 1, 0], pos[k, i + 1, 1],
                                pos[ll, j, 0], pos[ll, j, 1], pos[ll, j + 1, 0],
                                pos[ll, j + 1, 1])
                            if d2 < best:
                                best = d2
                                bi = i
                                bj = j
                                bt = t
                                bu = u
            if bi < 0:
                continue
            dist = math.sqrt(best)
            if dist == 0.0:
                continue
            px = pos[k, bi, 0] + bt * (pos[k, bi + 1, 0] - pos[k, bi, 0])
            py = pos[k, bi, 1] + bt * (pos[k, bi + 1, 1] - pos[k, bi, 1])
            qx = pos[ll, bj, 0] + bu * (pos[ll, bj + 1, 0] - pos[ll, bj, 0])
            qy = pos[ll, bj, 1] + bu * (pos[ll, bj + 1, 1] - pos[ll, bj, 1])
            nx = (px - qx) / dist
            ny = (py - qy) / dist
            # the arcs, not the chords: each one's bulge there along the normal, or (a
            # segment of several pieces) its bound either way
            bkx, bky = _bulge(pos, k, bi, bt, sag, e_dir, n_dir, 0)
            blx, bly = _bulge(pos, ll, bj, bu, sag, e_dir, n_dir, 0)
            gap = (dist + (bkx - blx) * nx + (bky - bly) * ny - 2.0 * hh - sag[k, bi, 1]
                   - sag[ll, bj, 1])
            if -gap > deepest:
                deepest = -gap
            if gap >= margin:
                continue
            count = _add(count, max_contacts, k, bi, bi + 1, 1.0 - bt, bt, nx, ny,
                         qx + hh * nx, qy + hh * ny, gap, strip_pair_key(k, ll),
                         c_k, c_i, c_w, c_n, c_x, c_g, c_key, ll, bj, bj + 1, 1.0 - bu, bu,
                         c_l, c_j, c_v)
    out.arc_deepest[0] = max(deepest, arc_deepest)
    return min(count, max_contacts), deepest


@njit(cache=True, inline='always')
def segment_sagitta(s: np.ndarray, pend: np.ndarray, pl: np.ndarray, ang: np.ndarray,
                    stuck: np.ndarray, sag: np.ndarray) -> None:
    """Fill ``sag[k, i, :]``, how strip k's mid-line departs from the segment's chord.

    Between stations i and i + 1 the mid-line is arcs of the pieces' curvatures
    ``ang[k, 2]`` (as :func:`.kinematics.place_strip` last placed it; ``pl`` the pieces'
    lengths). One arc (the segment is one piece): its signed sagitta ``theta' ds^2 / 8``
    in ``sag[k, i, 0]`` (the arc bulges from the chord by 4 t (1 - t) times it, against
    the strip's normal); several: ``sag[k, i, 1]``, the largest curvature times
    ``ds^2 / 8``, a bound on the departure either way. In ``sag[k, i, 2]`` the signed
    sagitta of the segment's mean curvature (of one piece: its own), the bulge of the
    penetration measure (off by the pieces' differences in curvature times ``ds^2 / 8``,
    a few nm here). A stuck strip keeps its last.
    """
    n_st = s.size
    for k in range(sag.shape[0]):
        if stuck[k]:
            continue
        for i in range(n_st - 1):
            ds = s[i + 1] - s[i]
            j0 = pend[i] + 1
            j1 = pend[i + 1]
            if j0 == j1:
                sag[k, i, 0] = 0.125 * ang[k, 2, j0] * ds * ds
                sag[k, i, 1] = 0.0
                sag[k, i, 2] = sag[k, i, 0]
                continue
            top = 0.0
            turn = 0.0
            for j in range(j0, j1 + 1):
                top = max(top, abs(ang[k, 2, j]))
                turn += ang[k, 2, j] * pl[j]
            sag[k, i, 0] = 0.0
            sag[k, i, 1] = 0.125 * top * ds * ds
            sag[k, i, 2] = 0.125 * turn * ds
        sag[k, n_st - 1, 0] = 0.0
        sag[k, n_st - 1, 1] = 0.0
        sag[k, n_st - 1, 2] = 0.0


@njit(cache=True, inline='always')
def _bulge(pos: np.ndarray, k: int, i: int, t: float, sag: np.ndarray, e_dir: np.ndarray,
           n_dir: np.ndarray, which: int) -> tuple[float, float]:
    """Strip k's arc less its chord at ``t`` of segment i, from ``sag[k, i, which]``.

    ``which`` 0: a segment of one piece (else 0); 2: the mean curvature's arc of any
    segment (:func:`segment_sagitta`).
    """
    cx = pos[k, i + 1, 0] - pos[k, i, 0]
    cy = pos[k, i + 1, 1] - pos[k, i, 1]
    ln = math.hypot(cx, cy)
    ca = (cx * e_dir[k, 0] + cy * e_dir[k, 1]) / ln     # the chord at angle a in (e, n)
    sa = (cx * n_dir[k, 0] + cy * n_dir[k, 1]) / ln
    b = -4.0 * sag[k, i, which] * t * (1.0 - t)         # against the normal -sin a e + cos a n
    return (b * (-sa * e_dir[k, 0] + ca * n_dir[k, 0]),
            b * (-sa * e_dir[k, 1] + ca * n_dir[k, 1]))


@njit(cache=True, inline='always')
def segment_segment(ax: float, ay: float, bx: float, by: float, cx: float, cy: float,
                    dx: float, dy: float) -> tuple[float, float, float]:
    """Return the squared distance of segments a-b and c-d, and their nearest points.

    ``t`` on a-b and ``u`` on c-d, each in [0, 1] (two crossing segments: 0 at the
    crossing).
    """
    e1x = bx - ax
    e1y = by - ay
    e2x = dx - cx
    e2y = dy - cy
    rx = ax - cx
    ry = ay - cy
    a = e1x * e1x + e1y * e1y
    e = e2x * e2x + e2y * e2y
    f = e2x * rx + e2y * ry
    c = e1x * rx + e1y * ry
    b = e1x * e2x + e1y * e2y
    den = a * e - b * b
    t = 0.0
    if den > 1e-14 * a * e:
        t = min(1.0, max(0.0, (b * f - c * e) / den))
    u = (b * t + f) / e
    if u < 0.0:
        u = 0.0
        t = min(1.0, max(0.0, -c / a))
    elif u > 1.0:
        u = 1.0
        t = min(1.0, max(0.0, (b - c) / a))
    qx = rx + t * e1x - u * e2x
    qy = ry + t * e1y - u * e2y
    return qx * qx + qy * qy, t, u


@njit(cache=True, inline='always')
def _add(count: int, cap: int, k: int, i0: int, i1: int, w0: float, w1: float, nx: float,
         ny: float, xx: float, xy: float, gap: float, key: int, c_k: np.ndarray,
         c_i: np.ndarray, c_w: np.ndarray, c_n: np.ndarray, c_x: np.ndarray,
         c_g: np.ndarray, c_key: np.ndarray, other: int, j0: int, j1: int, v0: float,
         v1: float, c_l: np.ndarray, c_j: np.ndarray, c_v: np.ndarray) -> int:
    if cap == 0:
        return count
    slot = count
    if count >= cap:
        # full: replace the candidate with the largest gap if this one is nearer
        worst = 0
        for r in range(cap):
            if c_g[r] > c_g[worst]:
                worst = r
        if c_g[worst] <= gap:
            return count
        slot = worst
    c_k[slot] = k
    c_i[slot, 0] = i0
    c_i[slot, 1] = i1
    c_w[slot, 0] = w0
    c_w[slot, 1] = w1
    c_n[slot, 0] = nx
    c_n[slot, 1] = ny
    c_x[slot, 0] = xx
    c_x[slot, 1] = xy
    c_g[slot] = gap
    c_key[slot] = key
    c_l[slot] = other
    c_j[slot, 0] = j0
    c_j[slot, 1] = j1
    c_v[slot, 0] = v0
    c_v[slot, 1] = v1
    return count + 1 if count < cap else count
