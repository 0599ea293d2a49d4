"""Strip kinematics: one arc, and a strip's deformed mid-line in the motor plane.

A strip of arc length L is clamped at ``clamp`` with its undeformed axis ``e`` and bending
direction ``n`` (unit vectors of the motor plane). Its electrical curvature ``kappa`` bends
it into an exact arc (large deflection); the point at arc length s of that arc is
``clamp + X(s) e + D(s) n`` with ``X = sin(kappa s)/kappa``, ``D = (1 - cos(kappa s))/kappa``
(:func:`arc_point`), its tangent ``tau(s) = cos(theta) e + sin(theta) n`` and normal
``nu(s) = -sin(theta) e + cos(theta) n``, ``theta = kappa s``.

On top of the arc the linear FEM gives the elastic deflection ``w(s)``: the reduced model's
lateral mid-line deflection minus its own linear response to the curvature (which the arc
replaces), ``w = rows(s) @ q - r(s) kappa``. The strip bends elastically about its deformed
shape: ``w'`` turns its tangent, ``theta(s) = kappa s + w'(s)``, and the inextensible
mid-line ``p(s) = clamp + int_0^s tau(theta) ds`` is, to first order in ``w``,

    p(s) = clamp + X(s) e + D(s) n + w(s) nu(s) + kappa int_0^s tau(sigma) w(sigma) d sigma

(integrating ``nu w'`` by parts, with ``nu' = -kappa tau``). The last term is what a
curved strip adds to a straight one: a force along the strip's tangent bends it (its line
of action passes the clamp at the arc's offset), so every component of a contact force
acts, through ``dp/dq``, on the modal coordinates (:func:`strip_jacobian`).

The integral is split at the first station ``s_0``: on ``[0, s_0]`` the cosine and sine of
``kappa sigma`` are expanded in powers of ``kappa`` against precomputed moments
``int sigma^p w_m`` (:data:`N_MOMENTS` terms, exact to round-off for ``|kappa s_0| < 2``),
between stations by Gauss points. The strip is taken inextensible except for the section's
axial compliance ``s / (E A)`` (in the contact solve only).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

#: Terms of the power series of cos/sin(kappa sigma) on [0, s_0]: the first left out is
#: below 2^N / N! = 2e-7 of the whole for |kappa s_0| <= 2 (1e-10 for |kappa s_0| <= 1.2,
#: the strips' range: |kappa L| <= 1 in eq 8).
N_MOMENTS = 14
#: Gauss points per interval between stations (and per FEM element piece inside one), by
#: default; the motor's closely spaced contact stations take one (the midpoint rule's error
#: there is below 1e-10 m).
GAUSS_POINTS = 3


@njit(cache=True)
def arc_point(kappa: float, s: float) -> tuple[float, float, float, float]:
    """Return ``(X, D, cos theta, sin theta)`` at arc length ``s`` of an arc.

    The arc has curvature ``kappa``, leaves the origin along +X and bends towards +D
    (theta = kappa s).
    """
    th = kappa * s
    c = math.cos(th)
    sn = math.sin(th)
    if abs(th) < 1e-4:
        t2 = th * th
        return s * (1.0 - t2 / 6.0), s * th * (0.5 - t2 / 24.0), c, sn
    return sn / kappa, (1.0 - c) / kappa, c, sn


@njit(cache=True)
def _arc_xd(kappa: float, s: float, c: float, sn: float) -> tuple[float, float]:
    """(X, D) of :func:`arc_point` from a known ``cos, sin`` of ``kappa s``."""
    th = kappa * s
    if abs(th) < 1e-4:
        t2 = th * th
        return s * (1.0 - t2 / 6.0), s * th * (0.5 - t2 / 24.0)
    return sn / kappa, (1.0 - c) / kappa


@njit(cache=True)
def arc_points(kappa: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`arc_point` over curvatures: return ``(X, D)`` arrays."""
    x = np.empty(kappa.size)
    d = np.empty(kappa.size)
    flat = kappa.ravel()
    for i in range(flat.size):
        x[i], d[i], _, _ = arc_point(flat[i], s)
    return x.reshape(kappa.shape), d.reshape(kappa.shape)




class StripShape(NamedTuple):
    """Where and how a strip's mid-line is evaluated: stations and their quadrature.

    ``s`` (n,) stations; ``rows`` (n, nr) and ``r_curv`` (n,) the lateral mid-line
    deflection per modal coordinate and per unit curvature there; ``mom`` (N_MOMENTS, nr)
    and ``mom_r`` (N_MOMENTS,) the moments ``int_0^{s_0} sigma^p / 1 ...`` of the same
    fields; ``gs``, ``gw``, ``grows``, ``gr`` the Gauss points between the stations and
    ``gend[i]`` how many of them lie below station i.
    """

    s: np.ndarray
    rows: np.ndarray
    r_curv: np.ndarray
    mom: np.ndarray
    mom_r: np.ndarray
    gs: np.ndarray
    gw: np.ndarray
    grows: np.ndarray
    gr: np.ndarray
    gend: np.ndarray
    uniform: bool             # equally spaced stations with one Gauss point (the midpoint)


def build_shape(stations_m: np.ndarray, rows_at: 'callable', element_edges_m: np.ndarray,
                static_curvature: np.ndarray, points: int = GAUSS_POINTS,
                split_elements: bool = True) -> StripShape:
    """Build the :class:`StripShape` of sorted stations.

    ``rows_at(x)`` returns the (len(x), nr) mid-line rows; ``element_edges_m`` are the FEM
    element boundaries (the rows are smooth inside an element); ``static_curvature`` is the
    modal static response to a unit curvature (so ``r = rows @ static_curvature``).
    """
    s = np.ascontiguousarray(stations_m, dtype=np.float64)
    if s.ndim != 1 or s.size < 1 or np.any(np.diff(s) <= 0) or s[0] < 0:
        raise ValueError('stations must be increasing and >= 0')
    gx, gwt = np.polynomial.legendre.leggauss(points)

    def gauss(a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
        inner = element_edges_m[(element_edges_m > a) & (element_edges_m < b)] \
            if split_elements else np.zeros(0)
        cuts = np.concatenate([[a], inner, [b]])
        xs, ws = [], []
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            xs.append(0.5 * (lo + hi) + 0.5 * (hi - lo) * gx)
            ws.append(0.5 * (hi - lo) * gwt)
        return np.concatenate(xs), np.concatenate(ws)

    rows = np.ascontiguousarray(rows_at(s))
    nr = rows.shape[1]
    # moments on [0, s_0], by a Gauss rule exact for the element polynomials times sigma^p
    mom = np.zeros((N_MOMENTS, nr))
    mom_r = np.zeros(N_MOMENTS)
    if s[0] > 0.0:
        hx, hw = np.polynomial.legendre.leggauss(N_MOMENTS // 2 + 3)
        cuts = np.concatenate([[0.0], element_edges_m[(element_edges_m > 0)
                                                      & (element_edges_m < s[0])], [s[0]]])
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            x = 0.5 * (lo + hi) + 0.5 * (hi - lo) * hx
            w = 0.5 * (hi - lo) * hw
            rx = rows_at(x)
            for p in range(N_MOMENTS):
                mom[p] += (w * x ** p) @ rx
        mom_r = mom @ static_curvature
    gs, gw, gend = [], [], []
    count = 0
    for i in range(1, s.size):
        x, w = gauss(s[i - 1], s[i])
        gs.append(x)
        gw.append(w)
        count += x.size
    gend = np.zeros(s.size, dtype=np.int64)
    acc = 0
    for i in range(1, s.size):
        acc += gs[i - 1].size
        gend[i] = acc
    gs_a = np.concatenate(gs) if gs else np.zeros(0)
    gw_a = np.concatenate(gw) if gw else np.zeros(0)
    grows = np.ascontiguousarray(rows_at(gs_a)) if gs_a.size else np.zeros((0, nr))
    uniform = bool(points == 1 and not split_elements and s.size > 1
                   and np.allclose(np.diff(s), s[1] - s[0], rtol=1e-12, atol=0.0))
    return StripShape(s=s, rows=rows, r_curv=rows @ static_curvature,
                      mom=np.ascontiguousarray(mom), mom_r=mom_r, gs=gs_a, gw=gw_a,
                      grows=grows, gr=grows @ static_curvature, gend=gend, uniform=uniform)


@njit(cache=True)
def place_strip(kappa: float, q: np.ndarray, shape: StripShape, clamp: np.ndarray,
                e_dir: np.ndarray, n_dir: np.ndarray, pos: np.ndarray, nu: np.ndarray,
                tau: np.ndarray) -> None:
    """Fill the positions, normals and tangents (n, 2) of one strip at ``shape.s``."""
    nr = q.size
    ce = 0.0
    cn = 0.0
    kp = 1.0
    for p in range(shape.mom.shape[0]):
        tp = -shape.mom_r[p] * kappa
        for m in range(nr):
            tp += shape.mom[p, m] * q[m]
        r = p % 4
        if r == 0:
            ce += kp * tp
        elif r == 1:
            cn += kp * tp
        elif r == 2:
            ce -= kp * tp
        else:
            cn -= kp * tp
        kp *= kappa / (p + 1)
    j = 0
    uniform = shape.uniform
    c = 1.0
    sn = 0.0
    ch = 1.0
    sh = 0.0
    if uniform:     # cos/sin by rotation through half a station spacing at a time
        c = math.cos(kappa * shape.s[0])
        sn = math.sin(kappa * shape.s[0])
        half = 0.5 * kappa * (shape.s[1] - shape.s[0])
        ch = math.cos(half)
        sh = math.sin(half)
    for i in range(shape.s.size):
        while j < shape.gend[i]:
            wj = -shape.gr[j] * kappa
            for m in range(nr):
                wj += shape.grows[j, m] * q[m]
            cj = c
            sj = sn
            if uniform:
                cn0 = c * ch - sn * sh
                sn = sn * ch + c * sh
                c = cn0
                cj = c
                sj = sn
            else:
                th = kappa * shape.gs[j]
                cj = math.cos(th)
                sj = math.sin(th)
            ce += shape.gw[j] * cj * wj
            cn += shape.gw[j] * sj * wj
            j += 1
        w = -shape.r_curv[i] * kappa
        for m in range(nr):
            w += shape.rows[i, m] * q[m]
        if uniform:
            if i > 0:
                cn0 = c * ch - sn * sh
                sn = sn * ch + c * sh
                c = cn0
            x, d = _arc_xd(kappa, shape.s[i], c, sn)
        else:
            x, d, c, sn = arc_point(kappa, shape.s[i])
        nx = -sn * e_dir[0] + c * n_dir[0]
        ny = -sn * e_dir[1] + c * n_dir[1]
        nu[i, 0] = nx
        nu[i, 1] = ny
        tau[i, 0] = c * e_dir[0] + sn * n_dir[0]
        tau[i, 1] = c * e_dir[1] + sn * n_dir[1]
        ax = x + kappa * ce
        dd = d + kappa * cn
        pos[i, 0] = clamp[0] + ax * e_dir[0] + dd * n_dir[0] + w * nx
        pos[i, 1] = clamp[1] + ax * e_dir[1] + dd * n_dir[1] + w * ny


@njit(cache=True)
def strip_jacobian(kappa: float, shape: StripShape, e_dir: np.ndarray, n_dir: np.ndarray,
                   nu: np.ndarray, jac: np.ndarray) -> None:
    """Fill ``jac`` (n, nr, 2): dp(s_i)/dq_m in the motor frame, for every station."""
    nr = shape.rows.shape[1]
    a = np.zeros(nr)
    b = np.zeros(nr)
    kp = 1.0
    for p in range(shape.mom.shape[0]):
        r = p % 4
        sg = 1.0 if r < 2 else -1.0
        for m in range(nr):
            if r % 2 == 0:
                a[m] += sg * kp * shape.mom[p, m]
            else:
                b[m] += sg * kp * shape.mom[p, m]
        kp *= kappa / (p + 1)
    j = 0
    for i in range(shape.s.size):
        while j < shape.gend[i]:
            th = kappa * shape.gs[j]
            cw = shape.gw[j] * math.cos(th)
            sw = shape.gw[j] * math.sin(th)
            for m in range(nr):
                a[m] += cw * shape.grows[j, m]
                b[m] += sw * shape.grows[j, m]
            j += 1
        for m in range(nr):
            jac[i, m, 0] = (shape.rows[i, m] * nu[i, 0]
                            + kappa * (a[m] * e_dir[0] + b[m] * n_dir[0]))
            jac[i, m, 1] = (shape.rows[i, m] * nu[i, 1]
                            + kappa * (a[m] * e_dir[1] + b[m] * n_dir[1]))
