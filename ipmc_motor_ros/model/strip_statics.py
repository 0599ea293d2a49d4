"""Static equilibrium of one geometrically exact strip under point loads.

The strip of the motor (:mod:`.kinematics`: the reduced FEM's modal coordinates ``q`` turn
the tangent of an inextensible mid-line) at rest under its eigen-curvature ``kappa`` and
forces at its stations, in its own frame: clamp at the origin, undeformed axis +x, bending
direction +y. Equilibrium is the stationarity of the FEM's strain energy less the loads'
work,

    omega^2 (q - q_kappa) = sum_i J_i(q)^T F_i,

with ``q_kappa`` the static response to the curvature (the exact arc) and ``J_i`` the
exact derivative of station i's position (:func:`.kinematics.strip_jacobian`). A force is
either fixed in direction or a follower (normal to the strip where it acts). The equations
are those the motor's compiled step comes to rest in; they are solved here by Newton's
method on the compliance form ``q - q_kappa - (J^T F) / omega^2``, in load increments.

Uses: the tests against the Euler elastica (tip loads, buckling), and the model's own
figures of the strip (blocking force, large-deflection stiffness).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .errors import SimulationError
from .kinematics import StripShape, build_shape, place_strip, strip_jacobian, tangent_turn
from .reduced import StripModel


class StripLoads(NamedTuple):
    """Forces at the stations (N).

    ``fixed`` (n, 2) in the strip frame, ``follower`` (n,) along the deformed strip normal
    where each acts.
    """

    fixed: np.ndarray
    follower: np.ndarray


class StripStatics:
    """One strip of ``strip_model`` with loads at ``stations_m`` (m from the clamp)."""

    def __init__(self, strip_model: StripModel, stations_m: np.ndarray) -> None:
        self.strip_model = strip_model
        self.shape: StripShape = build_shape(np.asarray(stations_m, dtype=float),
                                             strip_model.midline_rows,
                                             strip_model.element_edges_m,
                                             strip_model.static_curvature_response)
        self.stations_m = self.shape.s
        self._w2 = strip_model.modal_stiffness
        self._static_k = strip_model.static_curvature_response
        n = self.shape.s.size
        nr = strip_model.n_dofs
        self._clamp = np.zeros((1, 2))
        self._e = np.array([[1.0, 0.0]])
        self._n = np.array([[0.0, 1.0]])
        self._pos = np.zeros((1, n, 2))
        self._nu = np.zeros((1, n, 2))
        self._tau = np.zeros((1, n, 2))
        self._vals = np.zeros(self.shape.lin_t.shape[1])
        self._ang = np.zeros((1, 4, self.shape.pc.size))
        self._jac = np.zeros((1, n, nr, 2))
        self._ab = np.zeros((2, nr))
        self._all = np.ones((1, n), dtype=np.bool_)

    @property
    def n_dofs(self) -> int:
        """Number of modal coordinates."""
        return int(self._w2.size)

    def arc_state(self, kappa: float) -> np.ndarray:
        """Return the modal coordinates of the unloaded strip: the exact arc of ``kappa``."""
        return self._static_k * float(kappa)

    def place(self, kappa: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the stations' positions, tangents and normals (n, 2) at ``q``."""
        qq = np.ascontiguousarray(np.asarray(q, dtype=float).reshape(1, -1))
        place_strip(float(kappa), qq, 0, self.shape, self._clamp, self._e, self._n,
                    self._pos, self._nu, self._tau, self._vals, self._ang)
        return self._pos[0].copy(), self._tau[0].copy(), self._nu[0].copy()

    def turn_rad(self) -> float:
        """Return the range of the tangent angle of the last :meth:`place` (rad)."""
        return float(tangent_turn(self._ang, 0, self.shape.pl))

    def jacobian(self, kappa: float, q: np.ndarray) -> np.ndarray:
        """Return d position / dq at every station, (n, nr, 2), at ``q``."""
        self.place(kappa, q)
        strip_jacobian(0, self.shape, self._e, self._n, self._ang, self._jac, self._ab,
                       self._all)
        return self._jac[0].copy()

    def generalised_force(self, kappa: float, q: np.ndarray, loads: StripLoads) -> np.ndarray:
        """Return ``sum_i J_i^T F_i`` (the loads' modal force) at ``q``."""
        jac = self.jacobian(kappa, q)
        force = np.asarray(loads.fixed, dtype=float) \
            + np.asarray(loads.follower, dtype=float)[:, None] * self._nu[0]
        return np.einsum('imk,ik->m', jac, force)

    def residual(self, kappa: float, q: np.ndarray, loads: StripLoads) -> np.ndarray:
        """Return the equilibrium residual in compliance form (units of q)."""
        return q - self.arc_state(kappa) - self.generalised_force(kappa, q, loads) / self._w2

    def solve(self, kappa: float, loads: StripLoads, q0: np.ndarray | None = None,
              increments: int = 20, tol: float = 1e-13, max_iter: int = 50) -> np.ndarray:
        """Return the equilibrium ``q`` under ``loads`` (reached in ``increments`` steps).

        Newton's method with a finite-difference tangent at each increment of the loads
        from ``q0`` (default: the unloaded arc). SimulationError if it does not converge.
        """
        fixed = np.asarray(loads.fixed, dtype=float)
        follower = np.asarray(loads.follower, dtype=float)
        n = self.stations_m.size
        if fixed.shape != (n, 2) or follower.shape != (n,):
            raise SimulationError(f'loads must be ({n}, 2) fixed and ({n},) follower forces')
        q = self.arc_state(kappa) if q0 is None else np.array(q0, dtype=float)
        scale = np.maximum(np.abs(self.arc_state(kappa)), 1e-12)
        for step in range(1, increments + 1):
            part = StripLoads(fixed * step / increments, follower * step / increments)
            for _ in range(max_iter):
                r = self.residual(kappa, q, part)
                size = float(np.max(np.abs(r) / (np.abs(q) + scale)))
                if size < tol:
                    break
                tangent = np.empty((q.size, q.size))
                for m in range(q.size):
                    dq = 1e-7 * (abs(q[m]) + scale[m])
                    qp = q.copy()
                    qp[m] += dq
                    qm = q.copy()
                    qm[m] -= dq
                    tangent[:, m] = (self.residual(kappa, qp, part)
                                     - self.residual(kappa, qm, part)) / (2.0 * dq)
                q = q - np.linalg.solve(tangent, r)
            else:
                raise SimulationError(f'strip statics: no equilibrium at load step {step} of '
                                      f'{increments} (residual {size:.3g})')
        return q

    def buckling_load_n(self, direction: float = -1.0) -> float:
        """Return the smallest axial tip load of the straight strip at which it buckles (N).

        The straight strip under a tip force along its axis (``direction`` -1: towards the
        clamp) is at equilibrium for any force; it buckles where the tangent stiffness
        ``omega^2 - dQ/dq`` first loses its positive definiteness (a generalised eigenvalue
        problem of the elastic and the geometric stiffness).
        """
        import scipy.linalg as sla

        n = self.stations_m.size
        if abs(self.stations_m[-1] - self.strip_model.geometry.length_m) > 1e-12:
            raise SimulationError('buckling_load_n needs the tip as the last station')
        q0 = np.zeros(self.n_dofs)
        fixed = np.zeros((n, 2))
        fixed[-1, 0] = direction
        unit = StripLoads(fixed, np.zeros(n))
        geo = np.empty((q0.size, q0.size))
        for m in range(q0.size):
            dq = 1e-9 * math.sqrt(1.0 / self._w2[m])
            qp = q0.copy()
            qp[m] += dq
            qm = q0.copy()
            qm[m] -= dq
            geo[:, m] = (self.generalised_force(0.0, qp, unit)
                         - self.generalised_force(0.0, qm, unit)) / (2.0 * dq)
        geo = 0.5 * (geo + geo.T)
        vals = sla.eigvals(np.diag(self._w2), geo)     # omega^2 v = P G v
        loads = np.real(vals[np.isfinite(vals) & (np.abs(np.imag(vals)) < 1e-9 * np.abs(vals))])
        loads = loads[loads > 0]
        if loads.size == 0:
            raise SimulationError('the strip does not buckle under this load')
        return float(np.min(loads))
