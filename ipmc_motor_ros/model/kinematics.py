"""Strip kinematics: one arc, and a strip's geometrically exact mid-line in the motor plane.

A strip of arc length L is clamped at ``clamp`` with its undeformed axis ``e`` and bending
direction ``n`` (unit vectors of the motor plane). Its mid-line is inextensible, the
Kirchhoff rod of the plane: the point at arc length s is

    p(s) = clamp + int_0^s tau(theta(sigma)) d sigma,   tau(theta) = cos(theta) e + sin(theta) n

with the normal ``nu(theta) = -sin(theta) e + cos(theta) n`` and the tangent angle

    theta(s) = kappa s + w'(s),   w = rows(s) @ q - r(s) kappa.

The electrical curvature ``kappa`` alone bends the strip into an exact arc, theta = kappa s
(:func:`arc_point`: ``X = sin(kappa s)/kappa``, ``D = (1 - cos(kappa s))/kappa``); ``w`` is the
reduced FEM's lateral mid-line deflection less its own (linear) response to the curvature,
which the arc replaces, and its slope ``w'`` turns the tangent. The strain energy is the
FEM's quadratic form in ``q``: for the inextensible mid-line that is
``EI/2 int (theta' - kappa)^2 ds`` (the elastica), with the FEM's own stiffness, at any
deflection; at small deflection ``p`` is the FEM's own mid-line (``int_0^s w' = w``). So the
strip foreshortens as a solid does, and its length is L whatever its shape (the section's
axial compliance ``s / (E A)`` adds the stretch of the contacts' axial loads, in the
contact solve only).

The FEM's mid-line deflection is quadratic in each element, so ``w'`` is linear there and
``theta`` is linear on each *piece* (the strip cut at its element edges and stations): each
piece is an exact circular arc, whose chord is ``l sinc(theta' l / 2) tau(theta_mid)``. The
positions at the stations are therefore exact to round-off (:func:`place_strip`, summed from
the clamp, the tangent turned from piece to piece by a rotation); their derivative by the
modal coordinates is exact too (:func:`strip_jacobian`):

    dp(s_i)/dq_m = sum over the pieces below s_i of
        l sinc(theta' l/2) nu(theta_mid) w_m'(mid)
        - theta' l^3/12 (1 - (theta' l)^2/40) tau(theta_mid) w_m''

(the second term's series cut after (theta' l)^2, a relative 2e-8 for |theta' l| < 0.1),
which the contact solve uses to carry
every component of a contact force onto the modes: a force along a curved strip's tangent
bends it, a compressive one along a straight strip's axis has the geometric stiffness of
its turned pieces, and the strip buckles at the Euler load.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numpy as np
from numba import njit

#: Up to this angle (rad) a piece's turn and half its bending angle go by power series (the
#: first term left out below 0.5^16 / 16! = 7e-19 of the whole), beyond it (no state of the
#: motor's strips: 0.5 rad over a piece of 1.5 mm) by the library's cos and sin.
SERIES_LIMIT = 0.5
#: Up to this angle the pieces' turns and half bending angles go by series of degree 9 (the
#: first term left out below 0.1^10 / 10! = 3e-17): 0.1 rad over a piece of at most 1.5 mm
#: is a curvature of 65 1/m (eq 8 ends at 27).
SHORT_SERIES_LIMIT = 0.1
#: Two cut points closer than this share of the strip's length are one (a station on an
#: element edge).
CUT_TOLERANCE = 1e-9
#: Below this |kappa s| the arc's (X, D) come from their series (error below 1e-17 relative).
ARC_SERIES_BELOW = 1e-4


@njit(cache=True)
def arc_point(kappa: float, s: float) -> tuple[float, float, float, float]:
    """Return ``(X, D, cos theta, sin theta)`` at arc length ``s`` of an arc.

    The arc has curvature ``kappa``, leaves the origin along +X and bends towards +D
    (theta = kappa s).
    """
    c = math.cos(kappa * s)
    sn = math.sin(kappa * s)
    small = abs(kappa * s) < ARC_SERIES_BELOW
    x, d = arc_xd(kappa, 0.0 if small else 1.0 / kappa, s, c, sn, small)
    return x, d, c, sn


@njit(cache=True, inline='always')
def arc_xd(kappa: float, inv_kappa: float, s: float, c: float, sn: float,
           small: bool) -> tuple[float, float]:
    """``(X, D)`` of the arc at ``s`` from ``cos, sin`` of ``kappa s`` (the one arc formula).

    ``small``: ``|kappa s|`` below :data:`ARC_SERIES_BELOW`, where ``(1 - cos)/kappa`` would
    lose digits and the series is used.
    """
    if small:
        th = kappa * s
        t2 = th * th
        return s * (1.0 - t2 / 6.0), s * th * (0.5 - t2 / 24.0)
    return sn * inv_kappa, (1.0 - c) * inv_kappa


@njit(cache=True)
def arc_points(kappa: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`arc_point` over curvatures: return ``(X, D)`` arrays."""
    flat = kappa.ravel()
    x = np.empty(flat.size)
    d = np.empty(flat.size)
    for i in range(flat.size):
        x[i], d[i], _, _ = arc_point(flat[i], s)
    return x.reshape(kappa.shape), d.reshape(kappa.shape)




class StripShape(NamedTuple):
    """Where a strip's mid-line is evaluated: its stations and the pieces below them.

    ``s`` (n,) stations (arc length from the clamp); the strip from the clamp to its last
    station cut at every element edge and station into pieces of midpoint ``pc`` and length
    ``pl`` (n_p,); ``pend[i]`` the piece that ends at station i (-1: the station is the
    clamp). ``lin_t`` (nr, 2 n_p): per modal coordinate, the mid-line slope at each piece's
    midpoint, then its (constant) second derivative on each piece; ``lin_r`` (2 n_p,) the
    same of the modal static response to a unit curvature; ``lin`` is ``lin_t``
    transposed.
    """

    s: np.ndarray
    pc: np.ndarray
    pl: np.ndarray
    pend: np.ndarray
    lin_t: np.ndarray
    lin_r: np.ndarray
    lin: np.ndarray           # lin_t transposed (2 n_p, nr), contiguous per piece


def build_shape(stations_m: np.ndarray, rows_at: Callable[[np.ndarray, int], np.ndarray],
                element_edges_m: np.ndarray,
                static_curvature: np.ndarray) -> StripShape:
    """Build the :class:`StripShape` of sorted stations.

    ``rows_at(x, derivative)`` returns the (len(x), nr) mid-line rows (derivative 1: their
    slope, 2: their second derivative); ``element_edges_m`` are the FEM element boundaries,
    from 0 to L (the rows are quadratic between them); ``static_curvature`` is the modal
    static response to a unit curvature.
    """
    s = np.ascontiguousarray(stations_m, dtype=np.float64)
    edges = np.asarray(element_edges_m, dtype=np.float64)
    length = float(edges[-1])
    if s.ndim != 1 or s.size < 1 or np.any(np.diff(s) <= 0) or s[0] < 0 \
            or s[-1] > length * (1.0 + 1e-12):
        raise ValueError(f'stations must be increasing and lie in [0, {length}] m')
    if s[-1] <= CUT_TOLERANCE * length:
        raise ValueError('the last station must lie beyond the clamp')
    tol = CUT_TOLERANCE * length
    inner = edges[(edges > tol) & (edges < s[-1] - tol)]
    # (an element edge at a station is that station)
    inner = np.array([x for x in inner if np.min(np.abs(s - x)) > tol])
    cut = np.unique(np.concatenate([[0.0], inner, s[s > tol]]))
    pc = 0.5 * (cut[:-1] + cut[1:])
    pl = np.diff(cut)
    pend = (np.searchsorted(cut, s) - 1).astype(np.int64)    # -1: a station at the clamp
    pend[s <= tol] = -1
    slope = np.asarray(rows_at(pc, 1), dtype=np.float64)       # (n_p, nr)
    bend = np.asarray(rows_at(pc, 2), dtype=np.float64)
    lin_t = np.ascontiguousarray(np.hstack([slope.T, bend.T]))
    lin_r = np.concatenate([slope @ static_curvature, bend @ static_curvature])
    return StripShape(s=s, pc=np.ascontiguousarray(pc), pl=np.ascontiguousarray(pl),
                      pend=pend, lin_t=lin_t, lin_r=np.ascontiguousarray(lin_r),
                      lin=np.ascontiguousarray(lin_t.T))


@njit(cache=True, inline='always')
def _cos_sin_series(d: float) -> tuple[float, float]:
    """Return ``(cos d, sin d)`` by their power series, for ``|d| <= SERIES_LIMIT``."""
    d2 = d * d
    cd = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 * (
        1.0 / 40320.0 - d2 * (1.0 / 3628800.0 - d2 * (1.0 / 479001600.0
                                                       - d2 / 87178291200.0))))))
    sd = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0 - d2 * (
        1.0 / 362880.0 - d2 * (1.0 / 39916800.0 - d2 / 6227020800.0))))))
    return cd, sd


@njit(cache=True, inline='always')
def _sinc_series(x: float) -> float:
    """Return ``sin(x) / x`` by its power series, for ``|x| <= SERIES_LIMIT``."""
    x2 = x * x
    return 1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 5040.0 - x2 * (
        1.0 / 362880.0 - x2 * (1.0 / 39916800.0 - x2 / 6227020800.0)))))


@njit(cache=True, inline='always')
def place_strip(kappa: float, q: np.ndarray, k: int, shape: StripShape, clamp: np.ndarray,
                e_dir: np.ndarray, n_dir: np.ndarray, pos: np.ndarray, nu: np.ndarray,
                tau: np.ndarray, vals: np.ndarray, ang: np.ndarray) -> None:
    """Fill the positions, normals and tangents of strip ``k`` at the stations ``shape.s``.

    Row ``k`` of every array: ``q`` (N, nr) modal coordinates, ``clamp``, ``e_dir``,
    ``n_dir`` (N, 2), outputs ``pos``, ``nu``, ``tau`` (N, n, 2) in the motor frame, and
    ``ang`` (N, 4, n_p): each piece's ``cos theta``, ``sin theta`` at its midpoint and
    ``theta'`` (what :func:`strip_jacobian` reads; row 3 scratch); ``vals`` scratch of
    ``shape.lin_t.shape[1]``. Exact for the piecewise-linear tangent angle (module
    docstring): the pieces' turns and chords first (independent: the compiler vectorises
    them), then the one serial pass that turns the tangent from piece to piece. Inlined: a
    compiled call increments and decrements the reference count of every array it is
    passed.
    """
    pc, pl, pend = shape.pc, shape.pl, shape.pend
    lin_t, lin_r = shape.lin_t, shape.lin_r
    n_p = pc.size
    n_lin = lin_t.shape[1]
    nr = q.shape[1]
    n_st = pend.size
    # every angle functional at once, the modes outermost: independent sums pipeline
    for j in range(n_lin):
        vals[j] = -lin_r[j] * kappa
    for m in range(nr):
        qm = q[k, m]
        for j in range(n_lin):
            vals[j] += lin_t[m, j] * qm
    # each piece's midpoint angle (row 3), its turn from the last one's (cos, sin: rows 0,
    # 1) and its chord length (row 2), by short power series, which hold while every turn
    # and half bending angle is below SHORT_SERIES_LIMIT (checked by a sum of eighth
    # powers: a max would keep the loop from pipelining); else all again, exactly
    for j in range(n_p):
        ang[k, 3, j] = kappa * pc[j] + vals[j]
    ang[k, 0, 0] = ang[k, 3, 0]
    for j in range(1, n_p):
        ang[k, 0, j] = ang[k, 3, j] - ang[k, 3, j - 1]
    for j in range(n_p):
        ang[k, 2, j] = 0.5 * (kappa + vals[n_p + j]) * pl[j]
    s8 = 0.0
    for j in range(n_p):
        d = ang[k, 0, j]
        x = ang[k, 2, j]
        d2 = d * d
        x2 = x * x
        d4 = d2 * d2
        x4 = x2 * x2
        s8 += d4 * d4 + x4 * x4
        ang[k, 0, j] = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0
                                                                 - d2 / 40320.0)))
        ang[k, 1, j] = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (
            1.0 / 5040.0 - d2 / 362880.0))))
        ang[k, 2, j] = pl[j] * (1.0 - x2 * (1.0 / 6.0 - x2 * (1.0 / 120.0 - x2 * (
            1.0 / 5040.0 - x2 / 362880.0))))
    if s8 > SHORT_SERIES_LIMIT ** 8:
        _wild_pieces(kappa, ang, k, vals, pl)
    e0 = e_dir[k, 0]
    e1 = e_dir[k, 1]
    n0 = n_dir[k, 0]
    n1 = n_dir[k, 1]
    cx = clamp[k, 0]
    cy = clamp[k, 1]
    i = 0
    c = ang[k, 0, 0]
    sn = ang[k, 1, 0]
    while i < n_st and pend[i] < 0:      # stations at the clamp: theta(0) = theta_mid - half
        ce, se = _turn(c, sn, -0.5 * (kappa + vals[n_p]) * pl[0])
        _put(pos, nu, tau, k, i, cx, cy, e0, e1, n0, n1, ce, se)
        i += 1
    c = 1.0
    sn = 0.0
    px = 0.0
    pd = 0.0
    for j in range(n_p):
        cd = ang[k, 0, j]
        sd = ang[k, 1, j]
        chord = ang[k, 2, j]
        c, sn = c * cd - sn * sd, sn * cd + c * sd
        px += chord * c
        pd += chord * sn
        ang[k, 0, j] = c
        ang[k, 1, j] = sn
        ang[k, 2, j] = kappa + vals[n_p + j]
        while i < n_st and pend[i] == j:
            ce, se = _turn(c, sn, 0.5 * ang[k, 2, j] * pl[j])
            _put(pos, nu, tau, k, i, cx + px * e0 + pd * n0, cy + px * e1 + pd * n1,
                 e0, e1, n0, n1, ce, se)
            i += 1


@njit(cache=True, inline='always')
def tangent_turn(ang: np.ndarray, k: int, pl: np.ndarray) -> float:
    """Return the range of strip ``k``'s tangent angle along it (rad), as last placed.

    Over the ends of every piece (the angle is linear along a piece: its midpoint angle,
    row 3 of ``ang``, plus or minus half its curvature, row 2, times its length). Below pi
    a strip cannot touch itself: any two of its points ``l`` apart along it are at least
    ``l cos(turn / 2)`` apart.
    """
    lo = np.inf
    hi = -np.inf
    for j in range(pl.size):
        half = 0.5 * ang[k, 2, j] * pl[j]
        a = ang[k, 3, j] - half
        b = ang[k, 3, j] + half
        lo = min(lo, a, b)
        hi = max(hi, a, b)
    return hi - lo


@njit(cache=True)
def _wild_pieces(kappa: float, ang: np.ndarray, k: int, vals: np.ndarray,
                 pl: np.ndarray) -> None:
    """Redo the pieces' turns and chords of :func:`place_strip` beyond its short series.

    By the long series up to :data:`SERIES_LIMIT`, beyond it by the library's functions. A
    call of its own, not inlined: in the step, the rarely taken branch alone slowed the
    pieces' loop twofold.
    """
    n_p = pl.size
    for j in range(n_p):
        d = ang[k, 3, j] - (ang[k, 3, j - 1] if j > 0 else 0.0)
        x = 0.5 * (kappa + vals[n_p + j]) * pl[j]
        if abs(d) <= SERIES_LIMIT:
            ang[k, 0, j], ang[k, 1, j] = _cos_sin_series(d)
        else:
            ang[k, 0, j] = math.cos(d)
            ang[k, 1, j] = math.sin(d)
        ang[k, 2, j] = pl[j] * (_sinc_series(x) if abs(x) <= SERIES_LIMIT
                                else math.sin(x) / x)


@njit(cache=True, inline='always')
def _turn(c: float, sn: float, d: float) -> tuple[float, float]:
    """Return cos and sin of ``theta + d`` from those of ``theta``."""
    if abs(d) <= SERIES_LIMIT:
        cd, sd = _cos_sin_series(d)
    else:
        cd, sd = _cos_sin(d)
    return c * cd - sn * sd, sn * cd + c * sd


@njit(cache=True, inline='always')
def _sinc(x: float) -> float:
    """Return ``sin(x) / x`` (1 at 0)."""
    if abs(x) <= SERIES_LIMIT:
        return _sinc_series(x)
    return _cos_sin(x)[1] / x


@njit(cache=True)
def _cos_sin(d: float) -> tuple[float, float]:
    """Return ``(cos d, sin d)``.

    A call, not inlined: in a loop, a branch to the library's functions inlined there slows
    the common case.
    """
    return math.cos(d), math.sin(d)


@njit(cache=True, inline='always')
def _put(pos: np.ndarray, nu: np.ndarray, tau: np.ndarray, k: int, i: int, px: float,
         py: float, e0: float, e1: float, n0: float, n1: float, c: float, sn: float) -> None:
    """Station i of strip k at (px, py) with tangent angle of cosine c and sine sn."""
    pos[k, i, 0] = px
    pos[k, i, 1] = py
    tau[k, i, 0] = c * e0 + sn * n0
    tau[k, i, 1] = c * e1 + sn * n1
    nu[k, i, 0] = -sn * e0 + c * n0
    nu[k, i, 1] = -sn * e1 + c * n1


@njit(cache=True, inline='always')
def strip_jacobian(k: int, shape: StripShape, e_dir: np.ndarray, n_dir: np.ndarray,
                   ang: np.ndarray, jac: np.ndarray, ab: np.ndarray, need: np.ndarray) -> None:
    """Fill ``jac[k]`` (n, nr, 2): dp(s_i)/dq_m of strip k in the motor frame, per station.

    At the configuration :func:`place_strip` last placed strip k in (its ``ang`` row), at
    the stations ``need[k]`` (N, n bool) asks for (the others are left as they were);
    ``ab`` scratch (2, nr). The derivative of the exact positions (module docstring).
    """
    pl, pend, lin = shape.pl, shape.pend, shape.lin
    n_p = pl.size
    nr = lin.shape[1]
    n_st = pend.size
    last = -1
    for i in range(n_st):
        if need[k, i]:
            last = i
    if last < 0:
        return
    e0 = e_dir[k, 0]
    e1 = e_dir[k, 1]
    n0 = n_dir[k, 0]
    n1 = n_dir[k, 1]
    for m in range(nr):
        ab[0, m] = 0.0
        ab[1, m] = 0.0
    i = 0
    while i < n_st and pend[i] < 0:
        for m in range(nr):
            jac[k, i, m, 0] = 0.0
            jac[k, i, m, 1] = 0.0
        i += 1
    for j in range(pend[last] + 1):
        c = ang[k, 0, j]
        sn = ang[k, 1, j]
        dth = ang[k, 2, j]
        ln = pl[j]
        fa = ln * _sinc(0.5 * dth * ln)                     # along nu, per slope
        tl = dth * ln
        fb = tl * ln * ln / 12.0 * (1.0 - tl * tl / 40.0)   # along -tau, per 2nd derivative
        a0 = -sn * fa           # (e, n) components of fa nu and of -fb tau
        a1 = c * fa
        b0 = -c * fb
        b1 = -sn * fb
        for m in range(nr):
            ab[0, m] += a0 * lin[j, m] + b0 * lin[n_p + j, m]
            ab[1, m] += a1 * lin[j, m] + b1 * lin[n_p + j, m]
        while i < n_st and pend[i] == j:
            if need[k, i]:
                for m in range(nr):
                    jac[k, i, m, 0] = ab[0, m] * e0 + ab[1, m] * n0
                    jac[k, i, m, 1] = ab[0, m] * e1 + ab[1, m] * n1
            i += 1
