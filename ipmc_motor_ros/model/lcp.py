"""Linear complementarity: Lemke's complementary pivoting, and the frictional contact LCP.

``lemke(M, q)`` finds ``z >= 0`` with ``w = M z + q >= 0`` and ``w . z = 0``. For the
matrices the contact solve builds (a symmetric positive semi-definite Delassus matrix,
alone or inside the planar Coulomb friction form below) the algorithm terminates with a
solution (Cottle, Pang & Stone, *The Linear Complementarity Problem*, 1992, ch. 4; for the
friction form Anitescu & Potra, Nonlinear Dynamics 14, 1997), unless it runs into a
degenerate cycle, which the iteration cap turns into a reported failure.

Planar Coulomb friction as an LCP (Stewart & Trinkle 1996; exact in 2D, where the friction
cone has just the two directions +t and -t): per contact the normal force ``ln``, the
friction forces ``ba`` (along +t) and ``bb`` (along -t), and the slip magnitude ``sig``:

    g  = g0 + Wnn ln + Wnt (ba - bb)        >= 0  _|_  ln  >= 0
    sig + s                                  >= 0  _|_  ba  >= 0
    sig - s                                  >= 0  _|_  bb  >= 0
    mu ln - ba - bb                          >= 0  _|_  sig >= 0

with the slip ``s = s0 + Wtn ln + Wtt (ba - bb)``: a sticking contact has ``s = 0`` and
``|ba - bb| <= mu ln``; a slipping one has ``ba - bb = -mu ln sign(s)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit


# (one compiled loop nest: split, it would lose numba's inlining; C901 allowed)
@njit(cache=True)
def lemke(m: np.ndarray, q: np.ndarray, max_pivots: int) -> tuple[np.ndarray, bool]:  # noqa: C901
    """Solve the LCP (M, q) by Lemke's method with the covering vector of ones.

    Returns ``(z, ok)``; ``ok`` is False on a secondary ray or when ``max_pivots`` is hit.
    The ratio test breaks ties towards the artificial variable, then the lowest row, with a
    tolerance relative to the right-hand side.
    """
    n = q.size
    z = np.zeros(n)
    if n == 0:
        return z, True
    qmin = 0.0
    r = -1
    for i in range(n):
        if q[i] < qmin:
            qmin = q[i]
            r = i
    if r < 0:
        return z, True
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(q[i]))
    tol = 1e-13 * scale
    # tableau columns: w (0..n-1), z (n..2n-1), z0 (2n), rhs (2n+1)
    width = 2 * n + 2
    t = np.zeros((n, width))
    for i in range(n):
        t[i, i] = 1.0
        for j in range(n):
            t[i, n + j] = -m[i, j]
        t[i, 2 * n] = -1.0
        t[i, 2 * n + 1] = q[i]
    basis = np.empty(n, dtype=np.int64)
    for i in range(n):
        basis[i] = i
    entering = 2 * n
    for _ in range(max_pivots):
        # pivot on (r, entering)
        p = t[r, entering]
        for j in range(width):
            t[r, j] /= p
        for i in range(n):
            if i != r:
                f = t[i, entering]
                if f != 0.0:
                    for j in range(width):
                        t[i, j] -= f * t[r, j]
        leaving = basis[r]
        basis[r] = entering
        if leaving == 2 * n:
            for i in range(n):
                b = basis[i]
                if n <= b < 2 * n:
                    z[b - n] = max(t[i, 2 * n + 1], 0.0)
            return z, True
        entering = leaving + n if leaving < n else leaving - n
        # ratio test, ties broken lexicographically on the rows of the basis inverse
        # (columns 0..n-1 of the tableau), which rules out cycling
        r = -1
        best = np.inf
        for i in range(n):
            d = t[i, entering]
            if d > 1e-12:
                ratio = t[i, 2 * n + 1] / d
                if ratio < best - tol:
                    best = ratio
                    r = i
                elif ratio <= best + tol and r >= 0:
                    if basis[i] == 2 * n:
                        r = i
                        best = min(best, ratio)
                    elif basis[r] != 2 * n:
                        dr = t[r, entering]
                        for col in range(n):
                            a = t[i, col] / d
                            b = t[r, col] / dr
                            if a < b - 1e-15:
                                r = i
                                best = min(best, ratio)
                                break
                            if a > b + 1e-15:
                                break
        if r < 0:
            return z, False      # secondary ray
    return z, False


@njit(cache=True)
def friction_lcp(w: np.ndarray, g0: np.ndarray, s0: np.ndarray, mu: float, m: int,
                 max_pivots: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Solve the planar frictional contact LCP (module docstring) for ``m`` contacts.

    ``w`` is the (2m, 2m) Delassus matrix over [normal forces, tangential forces]. Returns
    ``(ln, lt, ok)`` with ``lt`` the friction force along +t. ``mu = 0`` solves the
    frictionless problem on the normal block alone.
    """
    ln = np.zeros(m)
    lt = np.zeros(m)
    if m == 0:
        return ln, lt, True
    # forces in units of displacement (times the largest compliance): entries of order one
    # for the pivoting, whatever the strips' and the rotor's compliances
    scale = 0.0
    for i in range(w.shape[0]):
        scale = max(scale, w[i, i])
    if not scale > 0.0:
        return ln, lt, False
    if mu <= 0.0:
        mm = np.empty((m, m))
        for i in range(m):
            for j in range(m):
                mm[i, j] = w[i, j] / scale
        z, ok = lemke(mm, g0[:m].copy(), max_pivots)
        for i in range(m):
            ln[i] = z[i] / scale
        return ln, lt, ok
    n = 4 * m
    big = np.zeros((n, n))
    q = np.zeros(n)
    for i in range(m):
        q[i] = g0[i]
        q[m + i] = s0[i]
        q[2 * m + i] = -s0[i]
        for j in range(m):
            wnn = w[i, j] / scale
            wnt = w[i, m + j] / scale
            wtn = w[m + i, j] / scale
            wtt = w[m + i, m + j] / scale
            big[i, j] = wnn
            big[i, m + j] = wnt
            big[i, 2 * m + j] = -wnt
            big[m + i, j] = wtn
            big[m + i, m + j] = wtt
            big[m + i, 2 * m + j] = -wtt
            big[2 * m + i, j] = -wtn
            big[2 * m + i, m + j] = -wtt
            big[2 * m + i, 2 * m + j] = wtt
        big[m + i, 3 * m + i] = 1.0
        big[2 * m + i, 3 * m + i] = 1.0
        big[3 * m + i, i] = mu
        big[3 * m + i, m + i] = -1.0
        big[3 * m + i, 2 * m + i] = -1.0
    z, ok = lemke(big, q, max_pivots)
    for i in range(m):
        ln[i] = z[i] / scale
        lt[i] = (z[m + i] - z[2 * m + i]) / scale
    return ln, lt, ok


@njit(cache=True)
def solve_dense(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, bool]:
    """Gaussian elimination with partial pivoting; ``ok`` False for a (near) singular ``a``."""
    n = b.size
    m = np.empty((n, n + 1))
    amax = 0.0
    for i in range(n):
        for j in range(n):
            m[i, j] = a[i, j]
            amax = max(amax, abs(a[i, j]))
        m[i, n] = b[i]
    x = np.zeros(n)
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(m[r, c]) > abs(m[piv, c]):
                piv = r
        if not abs(m[piv, c]) > 1e-14 * amax:
            return x, False
        if piv != c:
            for j in range(n + 1):
                tmp = m[c, j]
                m[c, j] = m[piv, j]
                m[piv, j] = tmp
        for r in range(c + 1, n):
            f = m[r, c] / m[c, c]
            if f != 0.0:
                for j in range(c, n + 1):
                    m[r, j] -= f * m[c, j]
    for i in range(n - 1, -1, -1):
        s = m[i, n]
        for j in range(i + 1, n):
            s -= m[i, j] * x[j]
        x[i] = s / m[i, i]
    return x, True


# contact status for the warm start
OPEN, STICK, SLIP_POS, SLIP_NEG = 0, 1, 2, 3


# (one compiled loop nest: split, it would lose numba's inlining; C901 allowed)
@njit(cache=True)
def solve_with_guess(w: np.ndarray, g0: np.ndarray, s0: np.ndarray, mu: float, m: int,  # noqa: C901
                     status: np.ndarray, tol_g: float) -> tuple[np.ndarray, np.ndarray, bool]:
    """Solve the contact problem assuming each contact's ``status``; check the result.

    Open contacts carry no force; closed ones have zero gap; sticking ones zero slip;
    slipping ones ``lt = -mu ln sign(slip)``. Returns ``(ln, lt, valid)``: valid when every
    complementarity and friction condition holds (gaps to ``tol_g``).
    """
    ln = np.zeros(m)
    lt = np.zeros(m)
    # unknowns: ln of each closed contact, lt of each sticking one
    col_n = -np.ones(m, dtype=np.int64)
    col_t = -np.ones(m, dtype=np.int64)
    k = 0
    for i in range(m):
        if status[i] != OPEN:
            col_n[i] = k
            k += 1
    for i in range(m):
        if status[i] == STICK and mu > 0.0:
            col_t[i] = k
            k += 1
    if k > 0:
        a = np.zeros((k, k))
        b = np.zeros(k)
        # force vector f (2m) = B x: f_n[i] = x[col_n], f_t[i] = x[col_t] or -+mu x[col_n]
        for i in range(m):
            for eq in range(2):          # 0: gap row, 1: slip row
                if eq == 0:
                    row = col_n[i]
                    wr = i
                    rhs = -g0[i]
                else:
                    row = col_t[i]
                    wr = m + i
                    rhs = -s0[i]
                if row < 0:
                    continue
                b[row] = rhs
                for j in range(m):
                    if col_n[j] >= 0:
                        a[row, col_n[j]] += w[wr, j]
                        if status[j] == SLIP_POS:
                            a[row, col_n[j]] -= mu * w[wr, m + j]
                        elif status[j] == SLIP_NEG:
                            a[row, col_n[j]] += mu * w[wr, m + j]
                    if col_t[j] >= 0:
                        a[row, col_t[j]] += w[wr, m + j]
        x, ok = solve_dense(a, b)
        if not ok:
            return ln, lt, False
        for i in range(m):
            if col_n[i] >= 0:
                ln[i] = x[col_n[i]]
                if col_t[i] >= 0:
                    lt[i] = x[col_t[i]]
                elif status[i] == SLIP_POS:
                    lt[i] = -mu * ln[i]
                elif status[i] == SLIP_NEG:
                    lt[i] = mu * ln[i]
    # check
    fmax = 0.0
    for i in range(m):
        fmax = max(fmax, abs(ln[i]))
    ftol = 1e-9 * fmax
    for i in range(m):
        if ln[i] < -ftol:
            return ln, lt, False
        g = g0[i]
        s = s0[i]
        for j in range(m):
            g += w[i, j] * ln[j] + w[i, m + j] * lt[j]
            s += w[m + i, j] * ln[j] + w[m + i, m + j] * lt[j]
        if status[i] == OPEN:
            if g < -tol_g:
                return ln, lt, False
        elif status[i] == STICK:
            if mu > 0.0 and abs(lt[i]) > mu * ln[i] + ftol:
                return ln, lt, False
        elif status[i] == SLIP_POS:
            if s < -tol_g:
                return ln, lt, False
        elif s > tol_g:
            return ln, lt, False
    return ln, lt, True


@njit(cache=True)
def classify(w: np.ndarray, g0: np.ndarray, s0: np.ndarray, mu: float, m: int,
             ln: np.ndarray, lt: np.ndarray, status: np.ndarray) -> None:
    """Set each contact's status from a solution (for the next step's warm start)."""
    fmax = 0.0
    for i in range(m):
        fmax = max(fmax, abs(ln[i]))
    for i in range(m):
        if ln[i] <= 1e-12 * fmax or ln[i] <= 0.0:
            status[i] = OPEN
        elif mu <= 0.0:
            status[i] = STICK           # closed (no friction: the slip is free)
        elif abs(lt[i]) < mu * ln[i] * (1.0 - 1e-9):
            status[i] = STICK
        else:
            status[i] = SLIP_POS if lt[i] < 0.0 else SLIP_NEG


@njit(cache=True)
def projected_gauss_seidel(w: np.ndarray, g0: np.ndarray, s0: np.ndarray, mu: float, m: int,
                           ln: np.ndarray, lt: np.ndarray, sweeps: int) -> float:
    """Refine ``(ln, lt)`` in place by projected Gauss-Seidel sweeps.

    Returns the largest remaining violation (a gap, in the units of ``g0``).

    The fallback when Lemke's method fails: each contact's normal force is relaxed on its
    own gap and clipped at zero, its friction force on its own slip and clipped to the
    Coulomb bound ``mu ln``.
    """
    for _ in range(sweeps):
        for i in range(m):
            g = g0[i]
            for j in range(m):
                g += w[i, j] * ln[j] + w[i, m + j] * lt[j]
            if w[i, i] > 0.0:
                ln[i] = max(0.0, ln[i] - g / w[i, i])
            if mu > 0.0:
                sl = s0[i]
                for j in range(m):
                    sl += w[m + i, j] * ln[j] + w[m + i, m + j] * lt[j]
                if w[m + i, m + i] > 0.0:
                    bound = mu * ln[i]
                    lt[i] = min(bound, max(-bound, lt[i] - sl / w[m + i, m + i]))
    worst = 0.0
    for i in range(m):
        g = g0[i]
        for j in range(m):
            g += w[i, j] * ln[j] + w[i, m + j] * lt[j]
        worst = max(worst, -g, g if ln[i] > 0.0 else 0.0)
    return worst


@njit(cache=True)
def active_set(w: np.ndarray, g0: np.ndarray, s0: np.ndarray, mu: float, m: int,
               status: np.ndarray, tol_g: float, iterations: int
               ) -> tuple[np.ndarray, np.ndarray, bool]:
    """Primal-dual active-set iterations from ``status`` (updated in place).

    Each iteration solves with the current states (:func:`solve_with_guess`) and moves
    every contact that violates its conditions to the state the violation points to: an
    open contact that penetrates closes (sticking), a closed one pulling opens, a sticking
    one beyond its friction bound slips the way its friction force points, a slipping one
    whose slip reverses sticks. Returns the first valid solution, or ``ok = False``.
    """
    for _ in range(iterations):
        ln, lt, ok = solve_with_guess(w, g0, s0, mu, m, status, tol_g)
        if ok:
            return ln, lt, True
        changed = False
        for i in range(m):
            g = g0[i]
            s = s0[i]
            for j in range(m):
                g += w[i, j] * ln[j] + w[i, m + j] * lt[j]
                s += w[m + i, j] * ln[j] + w[m + i, m + j] * lt[j]
            old = status[i]
            if old == OPEN:
                if g < -tol_g:
                    status[i] = STICK
            elif ln[i] < 0.0:
                status[i] = OPEN
            elif old == STICK:
                if mu > 0.0 and abs(lt[i]) > mu * ln[i]:
                    status[i] = SLIP_POS if lt[i] < 0.0 else SLIP_NEG
            elif old == SLIP_POS:
                if s < -tol_g:
                    status[i] = STICK
            elif s > tol_g:
                status[i] = STICK
            changed = changed or status[i] != old
        if not changed:
            break
    return np.zeros(m), np.zeros(m), False


# the solve's paths (what :func:`solve_contacts` returns besides the forces)
BY_ACTIVE_SET = 0        # from the warm start's states
BY_LEMKE = 1             # Lemke's method on the friction LCP
BY_SWEEPS = 2            # Gauss-Seidel sweeps, then exact from the states they point to
BY_SWEEPS_ALONE = 3      # Gauss-Seidel sweeps converged to the tolerance
UNSOLVED = -1            # none of them: the sweeps' last forces


@njit(cache=True)
def solve_contacts(w: np.ndarray, g0: np.ndarray, s0: np.ndarray, mu: float, m: int,
                   status: np.ndarray, iterations: int, max_pivots: int, sweeps: int,
                   max_sweeps: int, tol_g: float) -> tuple[np.ndarray, np.ndarray, int]:
    """Solve the contact step's LCP; return ``(ln, lt, path)``, a path named above.

    The active set from ``status`` (updated in place) first, as the last step's states
    are nearly always right; else Lemke's method; else Gauss-Seidel sweeps in rounds of
    ``sweeps`` up to ``max_sweeps``, after each round the exact active-set solve from the
    states the sweeps point to. Lemke's method can end on a secondary ray on the friction
    form, and the sweeps converge slowly where contacts along one strip are nearly
    dependent (condition numbers of 1e8 seen in a 1e-5 N m slam); the sweeps find the
    right states long before their forces converge, and the active set then gives the
    exact forces.
    """
    ln, lt, ok = active_set(w, g0, s0, mu, m, status, 1e-12, iterations)
    if ok:
        return ln, lt, BY_ACTIVE_SET
    ln, lt, ok = friction_lcp(w, g0, s0, mu, m, max_pivots)
    if ok:
        return ln, lt, BY_LEMKE
    ln = np.zeros(m)
    lt = np.zeros(m)
    done = 0
    while done < max_sweeps:
        worst = projected_gauss_seidel(w, g0, s0, mu, m, ln, lt, sweeps)
        done += sweeps
        classify(w, g0, s0, mu, m, ln, lt, status)
        ln2, lt2, ok = active_set(w, g0, s0, mu, m, status, 1e-12, iterations)
        if ok:
            return ln2, lt2, BY_SWEEPS
        if worst <= tol_g:
            return ln, lt, BY_SWEEPS_ALONE
    return ln, lt, UNSOLVED
