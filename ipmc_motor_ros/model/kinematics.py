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


@njit(cache=True)
def place_strip(kappa: float, q: np.ndarray, k: int, shape: StripShape, clamp: np.ndarray,
                e_dir: np.ndarray, n_dir: np.ndarray, pos: np.ndarray, nu: np.ndarray,
                tau: np.ndarray) -> None:
    """Fill the positions, normals and tangents of strip ``k`` at the stations ``s_``.

    Row ``k`` of every array: ``q`` (N, nr) modal coordinates, ``clamp``, ``e_dir``,
    ``n_dir`` (N, 2), outputs ``pos``, ``nu``, ``tau`` (N, n, 2) in the motor frame. (Rows,
    not views; and the fields of ``shape`` are read into locals once: in compiled code
    each read of a tuple field costs atomic reference counts.)
    """
    s_, gs, gw, gend = shape.s, shape.gs, shape.gw, shape.gend
    lin_t, lin_r = shape.lin_t, shape.lin_r
    n_mom = shape.mom.shape[0]
    n_g = gs.size
    nr = q.shape[1]
    # every linear functional at once, the modes outermost: independent sums pipeline
    n_lin = lin_t.shape[1]
    vals = np.empty(n_lin)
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
    ce = 0.0
    cn = 0.0
    kp = 1.0
    for p in range(n_mom):
        tp = vals[p]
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
        c = math.cos(kappa * s_[0])
        sn = math.sin(kappa * s_[0])
        half = 0.5 * kappa * (s_[1] - s_[0])
        ch = math.cos(half)
        sh = math.sin(half)
    for i in range(s_.size):
        while j < gend[i]:
            wj = vals[n_mom + j]
            cj = c
            sj = sn
            if uniform:
                cn0 = c * ch - sn * sh
                sn = sn * ch + c * sh
                c = cn0
                cj = c
                sj = sn
            else:
                th = kappa * gs[j]
                cj = math.cos(th)
                sj = math.sin(th)
            ce += gw[j] * cj * wj
            cn += gw[j] * sj * wj
            j += 1
        w = vals[n_mom + n_g + i]
        if uniform:
            if i > 0:
                cn0 = c * ch - sn * sh
                sn = sn * ch + c * sh
                c = cn0
            x, d = _arc_xd(kappa, s_[i], c, sn)
        else:
            x, d, c, sn = arc_point(kappa, s_[i])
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


@njit(cache=True)
def strip_jacobian(kappa: float, k: int, shape: StripShape, e_dir: np.ndarray,
                   n_dir: np.ndarray, nu: np.ndarray, jac: np.ndarray) -> None:
    """Fill ``jac[k]`` (n, nr, 2): dp(s_i)/dq_m of strip k in the motor frame, per station.

    ``e_dir``, ``n_dir`` (N, 2), ``nu`` (N, n, 2) as from :func:`place_strip`.
    """
    s_, rows, _r_curv, mom, _mom_r, gs, gw, grows, _gr, gend = (
        shape.s, shape.rows, shape.r_curv, shape.mom, shape.mom_r, shape.gs, shape.gw,
        shape.grows, shape.gr, shape.gend)
    nr = rows.shape[1]
    a = np.zeros(nr)
    b = np.zeros(nr)
    kp = 1.0
    for p in range(mom.shape[0]):
        r = p % 4
        sg = 1.0 if r < 2 else -1.0
        for m in range(nr):
            if r % 2 == 0:
                a[m] += sg * kp * mom[p, m]
            else:
                b[m] += sg * kp * mom[p, m]
        kp *= kappa / (p + 1)
    j = 0
    for i in range(s_.size):
        while j < gend[i]:
            th = kappa * gs[j]
            cw = gw[j] * math.cos(th)
            sw = gw[j] * math.sin(th)
            for m in range(nr):
                a[m] += cw * grows[j, m]
                b[m] += sw * grows[j, m]
            j += 1
        for m in range(nr):
            jac[k, i, m, 0] = (rows[i, m] * nu[k, i, 0]
                               + kappa * (a[m] * e_dir[k, 0] + b[m] * n_dir[k, 0]))
            jac[k, i, m, 1] = (rows[i, m] * nu[k, i, 1]
                               + kappa * (a[m] * e_dir[k, 1] + b[m] * n_dir[k, 1]))
