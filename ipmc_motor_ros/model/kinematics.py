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
    lin_t: np.ndarray         # [mom; grows; rows] stacked and transposed (nr, n): every
    #                           linear functional of q, the functionals contiguous
    lin_r: np.ndarray         # [mom_r; gr; r_curv]: the same of the static curvature response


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
    gr = grows @ static_curvature
    r_curv = rows @ static_curvature
    return StripShape(s=s, rows=rows, r_curv=r_curv, mom=np.ascontiguousarray(mom),
                      mom_r=mom_r, gs=gs_a, gw=gw_a, grows=grows, gr=gr, gend=gend,
                      uniform=uniform,
                      lin_t=np.ascontiguousarray(np.vstack([mom, grows, rows]).T),
                      lin_r=np.concatenate([mom_r, gr, r_curv]))


#: 1 / (p + 1), p = 0, 1, ...: the power series' factorials by multiplication
_INV_INT = 1.0 / np.arange(1.0, N_MOMENTS + 1.0)


@njit(cache=True, inline='always')
def _series(kappa: float, vals: np.ndarray, n_mom: int) -> tuple[float, float]:
    """``sum_p c_p kappa^p / p! vals[p]`` for cos (even p) and sin (odd p): ``(ce, cn)``."""
    ce = 0.0
    cn = 0.0
    kp = 1.0
    for p in range(0, n_mom, 4):
        ce += kp * vals[p]
        kp *= kappa * _INV_INT[p]
        if p + 1 < n_mom:
            cn += kp * vals[p + 1]
            kp *= kappa * _INV_INT[p + 1]
        if p + 2 < n_mom:
            ce -= kp * vals[p + 2]
            kp *= kappa * _INV_INT[p + 2]
        if p + 3 < n_mom:
            cn -= kp * vals[p + 3]
            kp *= kappa * _INV_INT[p + 3]
    return ce, cn


@njit(cache=True, inline='always')
def _turn(c: float, sn: float, ch: float, sh: float) -> tuple[float, float]:
    """Return cos and sin of ``theta + half`` from those of ``theta`` and ``half``."""
    return c * ch - sn * sh, sn * ch + c * sh


@njit(cache=True, inline='always')
def place_strip(kappa: float, q: np.ndarray, k: int, shape: StripShape, clamp: np.ndarray,
                e_dir: np.ndarray, n_dir: np.ndarray, pos: np.ndarray, nu: np.ndarray,
                tau: np.ndarray, vals: np.ndarray) -> None:
    """Fill the positions, normals and tangents of strip ``k`` at the stations ``s_``.

    Row ``k`` of every array: ``q`` (N, nr) modal coordinates, ``clamp``, ``e_dir``,
    ``n_dir`` (N, 2), outputs ``pos``, ``nu``, ``tau`` (N, n, 2) in the motor frame;
    ``vals`` scratch of ``shape.lin_t.shape[1]``. For a fixed ``kappa`` the positions are
    affine in ``q`` (:func:`strip_jacobian` is their exact derivative). Inlined: a compiled
    call increments and decrements the reference count of every array it is passed.
    """
    s_, gs, gw, gend = shape.s, shape.gs, shape.gw, shape.gend
    lin_t, lin_r = shape.lin_t, shape.lin_r
    n_mom = shape.mom.shape[0]
    n_g = gs.size
    nr = q.shape[1]
    # every linear functional at once, the modes outermost: independent sums pipeline
    n_lin = lin_t.shape[1]
    for j in range(n_lin):
        vals[j] = -lin_r[j] * kappa
    for m in range(nr):
        qm = q[k, m]
        for j in range(n_lin):
            vals[j] += lin_t[m, j] * qm
    e0 = e_dir[k, 0]
    e1 = e_dir[k, 1]
    n0 = n_dir[k, 0]
    n1 = n_dir[k, 1]
    ce, cn = _series(kappa, vals, n_mom)
    uniform = shape.uniform
    c = 1.0
    sn = 0.0
    ch = 1.0
    sh = 0.0
    if uniform:     # cos/sin by rotation through half a station spacing at a time
        c = math.cos(kappa * s_[0])
        sn = math.sin(kappa * s_[0])
        half = 0.5 * kappa * (s_[1] - s_[0])
        ch = math.cos(half)
        sh = math.sin(half)
    small = abs(kappa * s_[s_.size - 1]) < ARC_SERIES_BELOW
    inv_k = 0.0 if small else 1.0 / kappa
    j = 0
    for i in range(s_.size):
        if uniform:
            if i > 0:    # the midpoint between stations i-1 and i, then station i
                cm, sm = _turn(c, sn, ch, sh)
                wj = vals[n_mom + j] * gw[j]
                ce += cm * wj
                cn += sm * wj
                j += 1
                c, sn = _turn(cm, sm, ch, sh)
        else:
            while j < gend[i]:
                th = kappa * gs[j]
                wj = vals[n_mom + j] * gw[j]
                ce += math.cos(th) * wj
                cn += math.sin(th) * wj
                j += 1
            c = math.cos(kappa * s_[i])
            sn = math.sin(kappa * s_[i])
        w = vals[n_mom + n_g + i]
        x, d = arc_xd(kappa, inv_k, s_[i], c, sn, small)
        nx = -sn * e0 + c * n0
        ny = -sn * e1 + c * n1
        nu[k, i, 0] = nx
        nu[k, i, 1] = ny
        tau[k, i, 0] = c * e0 + sn * n0
        tau[k, i, 1] = c * e1 + sn * n1
        ax = x + kappa * ce
        dd = d + kappa * cn
        pos[k, i, 0] = clamp[k, 0] + ax * e0 + dd * n0 + w * nx
        pos[k, i, 1] = clamp[k, 1] + ax * e1 + dd * n1 + w * ny


@njit(cache=True, inline='always')
def strip_jacobian(kappa: float, k: int, shape: StripShape, e_dir: np.ndarray,
                   n_dir: np.ndarray, nu: np.ndarray, jac: np.ndarray, ab: np.ndarray) -> None:
    """Fill ``jac[k]`` (n, nr, 2): dp(s_i)/dq_m of strip k in the motor frame, per station.

    ``e_dir``, ``n_dir`` (N, 2), ``nu`` (N, n, 2) as from :func:`place_strip`; ``ab``
    scratch (2, nr). The derivative is exact: :func:`place_strip` is affine in ``q``.
    """
    s_, rows, mom, gs, gw, gend = shape.s, shape.rows, shape.mom, shape.gs, shape.gw, shape.gend
    grows = shape.grows
    nr = rows.shape[1]
    n_mom = mom.shape[0]
    for m in range(nr):
        ab[0, m] = 0.0
        ab[1, m] = 0.0
    kp = 1.0
    for p in range(n_mom):
        r = p % 4
        f = kp if r < 2 else -kp
        row = 0 if r % 2 == 0 else 1
        for m in range(nr):
            ab[row, m] += f * mom[p, m]
        kp *= kappa * _INV_INT[p]
    uniform = shape.uniform
    c = 1.0
    sn = 0.0
    ch = 1.0
    sh = 0.0
    if uniform:     # the midpoints' cos/sin by rotation, as in place_strip
        c = math.cos(kappa * s_[0])
        sn = math.sin(kappa * s_[0])
        half = 0.5 * kappa * (s_[1] - s_[0])
        ch = math.cos(half)
        sh = math.sin(half)
    e0 = e_dir[k, 0]
    e1 = e_dir[k, 1]
    n0 = n_dir[k, 0]
    n1 = n_dir[k, 1]
    j = 0
    for i in range(s_.size):
        while j < gend[i]:
            if uniform:
                cm, sm = _turn(c, sn, ch, sh)
                c, sn = _turn(cm, sm, ch, sh)
            else:
                th = kappa * gs[j]
                cm = math.cos(th)
                sm = math.sin(th)
            cw = gw[j] * cm
            sw = gw[j] * sm
            for m in range(nr):
                ab[0, m] += cw * grows[j, m]
                ab[1, m] += sw * grows[j, m]
            j += 1
        nx = nu[k, i, 0]
        ny = nu[k, i, 1]
        for m in range(nr):
            a = kappa * ab[0, m]
            b = kappa * ab[1, m]
            jac[k, i, m, 0] = rows[i, m] * nx + a * e0 + b * n0
            jac[k, i, m, 1] = rows[i, m] * ny + a * e1 + b * n1
