"""Real-time strip mechanics: a reduced modal model and a full-FEM stepping mode.

Both modes integrate ``M u'' + C u' + K u = f_k k(t) + c F(t)`` (clamped strip, see
:mod:`.fem` for the frame and loads) with **backward (implicit) Euler** at a fixed step:

- unconditionally stable and L-stable: modes far above what the step resolves are not
  just kept bounded but annihilated, so the static-correction vectors (which stand for all
  truncated high modes) behave quasi-statically, as the truncated modes of the full model
  do under the same scheme; this is what lets the reduced model match the full one;
- exact in statics (a constant load converges to ``K^-1 f``) and first order in time; its
  numerical damping ratio on a mode of angular frequency ``w`` is about ``w dt / 2`` (3.8 %
  for the 12 Hz first bending mode of sample 1 at 1 kHz, 0.4 % at 10 kHz);
- the step's tip response to a force applied at the end of the step is linear with a
  single scalar compliance ``c_tip @ b_force``, which is what a SOFA-style compliance
  contact solve needs (SOFA's EulerImplicit solver is the same scheme);
- the generalised-alpha family would be second order with tunable dissipation, but it
  needs the previous load in the state and an intermediate-time force, which muddies the
  "force at the end of the step" contact interface; at 1 kHz the first-order error is small.

Damping: Rayleigh ``C = a0 M + a1 K`` with damping ratio ``damping_ratio`` at the first two
bending frequencies (higher modes more damped), identical in both modes.

Reduced mode: Ritz basis = the ``n_modes`` lowest mass-normalised eigenvectors plus the two
static responses ``K^-1 f_k`` and ``K^-1 c`` (M-orthogonalised), re-diagonalised, so the
static response to curvature and tip force is that of the full FEM to round-off. The basis
data are cached on disk (``np.savez``) keyed by a SHA-256 of geometry, material,
resolution, number of modes and :data:`FORMAT_VERSION`; a corrupt, truncated or stale file
is rebuilt with a warning. Loading from the cache needs neither scikit-fem nor scipy.

Full mode: the same equations on all free DOFs, with the step matrix
``M/dt^2 + C/dt + K`` factorised once per ``dt`` (SuperLU).
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import tempfile
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Mapping, NamedTuple

import numpy as np
from numba import njit

from .errors import CacheError, ConfigError, SimulationError, excerpt
from .fem import StripGeometry, StripMaterial, get_resolution
from .mechanics import TIME_SCHEMES as TIME_SCHEMES
from .mechanics import MechanicsParams as MechanicsParams
from .mechanics import load_mechanics as load_mechanics
from .mechanics import mechanics_from_mapping as mechanics_from_mapping

LOG = logging.getLogger(__name__)

#: Bump when the cached arrays or their meaning change.
FORMAT_VERSION = 2
#: A static-correction vector whose M-norm left after removing the basis is below this share
#: of its own is dropped as dependent.
DEPENDENCE_TOLERANCE = 1e-7
MODES = ('reduced', 'full')


# --------------------------------------------------------------------------- compiled step


@njit(cache=True, inline='always')
def modal_predict(pq: np.ndarray, pv: np.ndarray, inv_s: np.ndarray, g_curv: np.ndarray,
                  q: np.ndarray, qd: np.ndarray, k: int, kappa: float, out: np.ndarray) -> None:
    """Backward-Euler modal coordinates at the end of a step with no contact force.

    ``(pq, pv, inv_s)`` from :meth:`StripModel.modal_step`; ``g_curv`` the modal load of a
    unit curvature (:attr:`StripModel.curvature_load`); ``kappa`` the curvature at the end
    of the step; row ``k`` of ``q``, ``qd`` and ``out`` (n_strips, n_dofs).
    """
    for m in range(q.shape[1]):
        out[k, m] = pq[m] * q[k, m] + pv[m] * qd[k, m] + inv_s[m] * g_curv[m] * kappa


@njit(cache=True, inline='always')
def modal_commit(inv_s: np.ndarray, q_free: np.ndarray, modal_force: np.ndarray,
                 q_prev: np.ndarray, qd_prev: np.ndarray, k: int, dt: float, vel_a: float,
                 vel_b: float, q: np.ndarray, qd: np.ndarray) -> None:
    """End of the step: the prediction plus the response to the modal force at its end.

    Row ``k`` of every (n_strips, n_dofs) array; the rates ``qd = vel_a (q - q_prev) / dt
    - vel_b qd_prev`` (backward Euler 1, 0; the midpoint rule 2, 1: :meth:`StripModel.modal_step`).
    """
    for m in range(q.shape[1]):
        qn = q_free[k, m] + inv_s[m] * modal_force[k, m]
        qd[k, m] = vel_a * (qn - q_prev[k, m]) / dt - vel_b * qd_prev[k, m]
        q[k, m] = qn


# --------------------------------------------------------------------------- interface


class _SystemPaths(NamedTuple):
    """A discrete system and its fast paths (reduced mode, one per dt)."""

    system: 'StripDiscreteSystem'
    update_t: np.ndarray          # [state, k, F] @ update_t = the next state
    tip_from_state: np.ndarray    # free tip deflection = state @ this + k * tip_from_curvature
    tip_from_curvature: float
    compliance: float             # one step's tip compliance (m/N)


@dataclass(frozen=True)
class StripDiscreteSystem:
    """Per-step linear update of one strip at a fixed ``dt_s`` (reduced mode).

    ``state_next = a @ state + b_curvature * k_next + b_force * F_next`` and
    ``tip_next = c_tip @ state_next``; ``c_tip @ b_force`` is the dynamic tip compliance of
    one step (m/N). State layout: ``[q (n_r), q_dot (n_r)]``, modal coordinates and rates.
    """

    dt_s: float
    a: np.ndarray
    b_curvature: np.ndarray
    b_force: np.ndarray
    c_tip: np.ndarray

    @property
    def tip_compliance_m_per_n(self) -> float:
        """Tip deflection per unit tip force applied at the end of the step (m/N)."""
        return float(self.c_tip @ self.b_force)


def cache_key(geometry: StripGeometry, material: StripMaterial, resolution: Any,
              n_modes: int, load_stations_m: tuple[float, ...] = ()) -> str:
    """SHA-256 over geometry, material, resolution, modes, load stations and format version."""
    res = get_resolution(resolution)
    payload = {
        'format_version': FORMAT_VERSION,
        'geometry': asdict(geometry),
        'material': asdict(material),
        'resolution': asdict(res) | {'intorder_used': res.quadrature_order},
        'n_modes': int(n_modes),
        'load_stations_m': [float(x).hex() for x in load_stations_m],
    }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode('utf-8')).hexdigest()


_ARRAYS = ('omega', 'rayleigh_omega', 'g_curvature', 'c_tip', 'surface_ref', 'surface_modes',
           'surface_faces', 'stats_values', 'scalars', 'midline_stations', 'midline_modes')
_STAT_NAMES = ('nodes', 'vertices', 'elements', 'dofs', 'free_dofs', 'quadrature_order')


def _rayleigh(zeta: float, w1: float, w2: float) -> tuple[float, float]:
    """Rayleigh coefficients (a0, a1) giving damping ratio ``zeta`` at ``w1`` and ``w2``."""
    if w2 <= w1 * (1 + 1e-9):
        return 0.0, 2.0 * zeta / w1
    return 2.0 * zeta * w1 * w2 / (w1 + w2), 2.0 * zeta / (w1 + w2)


class StripModel:
    """Linear dynamics of one clamped IPMC strip, for ``n_strips`` strips at once.

    ``mode='reduced'``: modal basis plus static correction (cached on disk);
    ``mode='full'``: all free FEM DOFs, prefactored sparse solve per ``dt``. Both have
    ``new_state``, ``begin_step``, ``end_step``, ``tip_deflection``, ``static_state`` and
    ``surface_vertices``; the state layouts differ (``n_state`` columns).
    """

    def __init__(self, geometry: StripGeometry, material: StripMaterial, *,
                 resolution: str, n_modes: int, damping_ratio: float, mode: str = 'reduced',
                 cache_dir: str | os.PathLike[str] | None = None,
                 use_cache: bool = True, load_stations_m: Any = ()) -> None:
        self.geometry = geometry
        stations = tuple(float(x) for x in np.atleast_1d(np.asarray(load_stations_m, float)))
        length = self.geometry.length_m
        if not all(math.isfinite(x) and 0.0 < x <= length for x in stations):
            raise ConfigError(f'StripModel load_stations_m must lie in (0, {length}] m, got '
                              f'{stations[:4]}...')
        #: Stations (m from the clamp) whose lateral point-load response the reduced basis
        #: holds exactly (static correction), for contact along the strip.
        self.load_stations_m = stations
        self.material = material
        self.resolution = resolution
        get_resolution(resolution)
        if mode not in MODES:
            raise ConfigError(f'StripModel mode = {excerpt(mode)}; allowed: {MODES}')
        if isinstance(n_modes, bool) or not isinstance(n_modes, int) or not 1 <= n_modes <= 64:
            raise ConfigError(f'StripModel n_modes = {excerpt(n_modes)} is out of range [1, 64]')
        if not (math.isfinite(damping_ratio) and 0.0 <= damping_ratio <= 1.0):
            raise ConfigError(f'StripModel damping_ratio = {excerpt(damping_ratio)} is out of '
                              'range [0, 1]')
        self.mode = mode
        self.n_modes = n_modes
        self.damping_ratio = float(damping_ratio)
        # no cache directory: build in memory, never read or write a cache file
        self.cache_dir = None if cache_dir is None else Path(os.path.expanduser(str(cache_dir)))
        use_cache = use_cache and self.cache_dir is not None
        self.cache_key = cache_key(self.geometry, self.material, resolution, n_modes,
                                   stations)
        self.loaded_from_cache = False
        self._systems: dict[float, Any] = {}
        self._last: tuple[Any, ...] | None = None
        if mode == 'reduced':
            data = self._load_or_build(use_cache)
            self._init_reduced(data)
        else:
            self._init_full()

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_params(cls, geometry: StripGeometry, params: MechanicsParams, *,
                    mode: str = 'reduced', **kwargs: Any) -> StripModel:
        """Build from :func:`load_mechanics` parameters (keyword args override)."""
        opts: dict[str, Any] = {'resolution': params.resolution, 'n_modes': params.n_modes,
                                'damping_ratio': params.damping_ratio,
                                'cache_dir': params.cache_dir}
        opts.update(kwargs)
        return cls(geometry, params.material, mode=mode, **opts)

    @property
    def cache_path(self) -> Path | None:
        """The cache file of this model's key (None without a cache directory)."""
        if self.cache_dir is None:
            return None
        return self.cache_dir / f'strip_{self.cache_key[:24]}.npz'

    def _load_or_build(self, use_cache: bool) -> dict[str, np.ndarray]:
        path = self.cache_path
        if path is None:
            use_cache = False
        if use_cache and path is not None and path.exists():
            try:
                data = self._read_cache(path)
                self.loaded_from_cache = True
                return data
            except CacheError as exc:
                msg = f'rebuilding the reduced strip model: {exc}'
                LOG.warning(msg)
                warnings.warn(msg, RuntimeWarning, stacklevel=3)
        data = self._build_reduced()
        if use_cache and path is not None:
            self._write_cache(path, data)
        return data

    def _read_cache(self, path: Path) -> dict[str, np.ndarray]:
        try:
            with np.load(path, allow_pickle=False) as npz:
                raw = {name: npz[name] for name in npz.files}
        except Exception as exc:  # noqa: BLE001 - any read failure means "do not trust"
            raise CacheError(f'cache file {path} is unreadable ({type(exc).__name__}: {exc})'
                             ) from exc
        for name in ('key', 'format_version', *_ARRAYS):
            if name not in raw:
                raise CacheError(f'cache file {path} lacks {excerpt(name)}')
        if int(raw['format_version']) != FORMAT_VERSION:
            raise CacheError(f'cache file {path} has format {int(raw["format_version"])}, '
                             f'expected {FORMAT_VERSION}')
        if str(raw['key']) != self.cache_key:
            raise CacheError(f'cache file {path} is stale (key {str(raw["key"])[:12]}..., '
                             f'expected {self.cache_key[:12]}...)')
        nr = raw['omega'].shape[0] if raw['omega'].ndim == 1 else -1
        n_mid = raw['midline_stations'].shape[0] if raw['midline_stations'].ndim == 1 else -1
        ok = (self.n_modes + 2 <= nr <= self.n_modes + 2 + len(self.load_stations_m)
              and n_mid >= 3 and raw['midline_modes'].shape == (n_mid, nr)
              and raw['g_curvature'].shape == (nr,)
              and raw['c_tip'].shape == (nr,) and raw['rayleigh_omega'].shape == (2,)
              and raw['surface_ref'].ndim == 2 and raw['surface_ref'].shape[1] == 3
              and raw['surface_modes'].shape == (raw['surface_ref'].shape[0] * 3, nr)
              and raw['surface_faces'].ndim == 2 and raw['scalars'].shape == (3,)
              and raw['stats_values'].shape == (len(_STAT_NAMES),))
        if not ok:
            raise CacheError(f'cache file {path} has inconsistent array shapes')
        for name in _ARRAYS:
            if not np.all(np.isfinite(raw[name])):
                raise CacheError(f'cache file {path}: {name} holds non-finite values')
        if np.any(raw['omega'] <= 0) or np.any(raw['rayleigh_omega'] <= 0):
            raise CacheError(f'cache file {path}: non-positive frequencies')
        faces = raw['surface_faces']
        if faces.size and (faces.min() < 0 or faces.max() >= raw['surface_ref'].shape[0]):
            raise CacheError(f'cache file {path}: surface faces index out of range')
        return raw

    def _write_cache(self, path: Path, data: Mapping[str, np.ndarray]) -> None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix='.tmp')
            try:
                with os.fdopen(fd, 'wb') as fh:
                    np.savez(fh, key=np.array(self.cache_key),
                             format_version=np.array(FORMAT_VERSION),
                             **data)  # type: ignore[arg-type]  # (numpy's stub: allow_pickle)
                os.replace(tmp, path)
            finally:
                if os.path.exists(tmp):
                    os.unlink(tmp)
        except OSError as exc:
            msg = f'cannot write the reduced-model cache {path}: {exc}'
            LOG.warning(msg)
            warnings.warn(msg, RuntimeWarning, stacklevel=3)

    def _assemble(self) -> Any:
        from .fem import assemble_strip
        return assemble_strip(self.geometry, self.material, self.resolution)

    def _build_reduced(self) -> dict[str, np.ndarray]:
        import scipy.linalg as sla

        fem = self._assemble()
        kff, mff = fem.kff, fem.mff
        omega_all, phi_all = fem.modes(max(self.n_modes, 2))
        phi = phi_all[:, :self.n_modes]
        free = fem.free
        from .fem import midline_interpolation

        mid_x = fem.midline_stations()
        mid = fem.midline_functionals()
        station_loads = (midline_interpolation(mid_x, np.array(self.load_stations_m))
                         @ mid.toarray()) if self.load_stations_m else np.zeros((0, free.size))
        loads = np.column_stack([fem.f_curvature[free], fem.c_tip[free],
                                 *[row[free] for row in station_loads]])
        psi = np.column_stack([fem.solve_free(loads[:, i]) for i in range(loads.shape[1])])
        static_tip = fem.c_tip[free] @ psi[:, :2]  # (per curvature, per force)
        # M-orthogonalise the static responses against the modes and each other (twice);
        # curvature and tip load are always kept, a station load whose response the basis
        # already holds (to DEPENDENCE_TOLERANCE) is dropped
        basis = [phi[:, i] for i in range(phi.shape[1])]
        for j in range(psi.shape[1]):
            v = psi[:, j].copy()
            norm0 = math.sqrt(v @ (mff @ v))
            for _ in range(2):
                for b in basis:
                    v -= b * (b @ (mff @ v))
            norm = math.sqrt(v @ (mff @ v))
            if j < 2 and not norm > 0:
                raise SimulationError('static correction vector lies in the modal basis')
            if j >= 2 and not norm > DEPENDENCE_TOLERANCE * norm0:
                continue
            basis.append(v / norm)
        t = np.column_stack(basis)
        kr = t.T @ (kff @ t)
        mr = t.T @ (mff @ t)
        w2, q = sla.eigh(0.5 * (kr + kr.T), 0.5 * (mr + mr.T))
        t = t @ q
        omega = np.sqrt(w2)
        g_curv = t.T @ loads[:, 0]
        c_red = t.T @ loads[:, 1]
        # surface rows of the basis (clamped DOFs stay zero)
        full_index = -np.ones(fem.basis.N, dtype=np.int64)
        full_index[free] = np.arange(free.size)
        sdofs = fem.surface_dofs.T.ravel()  # (n_v * 3,) vertex-major, xyz
        fi = full_index[sdofs]
        surf_modes = np.zeros((sdofs.size, t.shape[1]))
        surf_modes[fi >= 0] = t[fi[fi >= 0]]
        surf_ref = fem.mesh.p[:, fem.surface_nodes].T.copy()
        mid_modes = mid[:, free] @ t
        return {
            'midline_stations': mid_x,
            'midline_modes': mid_modes,
            'omega': omega,
            'rayleigh_omega': omega_all[:2].copy(),
            'g_curvature': g_curv,
            'c_tip': c_red,
            'surface_ref': surf_ref,
            'surface_modes': surf_modes,
            'surface_faces': fem.surface_faces.astype(np.int64),
            'stats_values': np.array([fem.stats[n] for n in _STAT_NAMES], dtype=np.int64),
            'scalars': np.array([static_tip[1], static_tip[0], omega_all[0]]),
        }

    def _common(self, stats: Mapping[str, int], scalars: np.ndarray, w12: np.ndarray,
                surface_ref: np.ndarray, surface_faces: np.ndarray) -> None:
        self.mesh_stats = {k: int(v) for k, v in stats.items()}
        self.static_tip_compliance_m_per_n = float(scalars[0])
        self.static_tip_per_curvature_m = float(scalars[1])
        self.first_frequency_hz = float(scalars[2] / (2.0 * math.pi))
        self.rayleigh_a0, self.rayleigh_a1 = _rayleigh(self.damping_ratio, float(w12[0]),
                                                       float(w12[1]))
        self._surface_ref = surface_ref
        self.surface_faces = surface_faces

    def _init_reduced(self, data: Mapping[str, np.ndarray]) -> None:
        self._omega = np.asarray(data['omega'], dtype=float)
        self._g_curv = np.asarray(data['g_curvature'], dtype=float)
        self._c_red = np.asarray(data['c_tip'], dtype=float)
        self._surface_modes = np.asarray(data['surface_modes'], dtype=float)
        stats = dict(zip(_STAT_NAMES, data['stats_values'].tolist()))
        self._common(stats, np.asarray(data['scalars'], dtype=float),
                     np.asarray(data['rayleigh_omega']),
                     np.asarray(data['surface_ref'], dtype=float),
                     np.asarray(data['surface_faces'], dtype=np.int64))
        self.n_dofs = int(self._omega.size)
        self.n_state = 2 * self.n_dofs
        self.modal_frequencies_hz = self._omega / (2.0 * math.pi)
        self._mid_x = np.asarray(data['midline_stations'], dtype=float)
        self._mid_modes = np.asarray(data['midline_modes'], dtype=float)

    def _init_full(self) -> None:
        fem = self._assemble()
        self._fem = fem
        free = fem.free
        self._kff = fem.kff
        self._mff = fem.mff
        self._f_curv = fem.f_curvature[free].copy()
        self._c_full = fem.c_tip[free].copy()
        omega, _ = fem.modes(2)
        static = np.array([fem.solve_free(self._c_full), fem.solve_free(self._f_curv)])
        scalars = np.array([self._c_full @ static[0], self._c_full @ static[1], omega[0]])
        surf_ref = fem.mesh.p[:, fem.surface_nodes].T.copy()
        self._common(fem.stats, scalars, omega, surf_ref, fem.surface_faces.astype(np.int64))
        self._cff = (self.rayleigh_a0 * self._mff + self.rayleigh_a1 * self._kff).tocsc()
        full_index = -np.ones(fem.basis.N, dtype=np.int64)
        full_index[free] = np.arange(free.size)
        self._surf_index = full_index[fem.surface_dofs.T.ravel()]
        self.n_dofs = int(free.size)
        self.n_state = 2 * self.n_dofs

    # ------------------------------------------------------------------ stepping

    @staticmethod
    def _check_dt(dt_s: float) -> float:
        dt = float(dt_s)
        if not (math.isfinite(dt) and 0.0 < dt <= 1.0):
            raise SimulationError(f'dt_s = {excerpt(dt_s)} is out of range (0, 1] s')
        return dt

    def discrete_system(self, dt_s: float) -> StripDiscreteSystem:
        """Return the backward-Euler update of one strip at step ``dt_s`` (reduced mode)."""
        if self.mode != 'reduced':
            raise SimulationError('discrete_system() is only available in reduced mode')
        dt = self._check_dt(dt_s)
        cached = self._systems.get(dt)
        if cached is not None:
            return cached.system
        pq, pv, inv_s = self.modal_step(dt)   # q_next = pq q + pv q_dot + inv_s load
        s = 1.0 / inv_s                         # per-mode step stiffness
        n = self._omega.size
        a = np.zeros((2 * n, 2 * n))
        idx = np.arange(n)
        a[idx, idx] = pq
        a[idx, n + idx] = pv
        a[n + idx, idx] = (pq - 1.0) / dt
        a[n + idx, n + idx] = pv / dt
        bk = np.concatenate([self._g_curv / s, self._g_curv / (s * dt)])
        bf = np.concatenate([self._c_red / s, self._c_red / (s * dt)])
        c = np.concatenate([self._c_red, np.zeros(n)])
        for arr in (a, bk, bf, c):
            arr.flags.writeable = False
        system = StripDiscreteSystem(dt_s=dt, a=a, b_curvature=bk, b_force=bf, c_tip=c)
        # fast paths: tip_free = state @ tip_from_state + k * tip_from_curvature;
        # [state, k, F] @ update_t = state_next
        update_t = np.vstack([a.T, bk, bf])
        extra = _SystemPaths(system, update_t, c @ a, float(c @ bk),
                             system.tip_compliance_m_per_n)
        self._systems[dt] = extra
        return system

    # ------------------------------------------------------------------ mid-line

    def midline_rows(self, x_m: Any, derivative: int = 0) -> np.ndarray:
        """Return the (len(x), n_dofs) map from modal coordinates to mid-line deflection.

        The lateral deflection at ``x_m`` (width average on the mid-plane; reduced mode), or
        with ``derivative`` 1 or 2 its slope or its second derivative along the strip.
        """
        if self.mode != 'reduced':
            raise SimulationError('midline_rows() is only available in reduced mode')
        from .fem import midline_interpolation

        return midline_interpolation(self._mid_x, x_m, derivative) @ self._mid_modes

    @property
    def element_edges_m(self) -> np.ndarray:
        """Element boundaries along the strip (m): the mid-line rows are smooth between."""
        return self._mid_x[::2].copy()

    @property
    def static_curvature_response(self) -> np.ndarray:
        """Modal static response to a unit eigen-curvature, ``g_k / omega^2`` (reduced)."""
        return self._g_curv / self._omega ** 2

    @property
    def curvature_load(self) -> np.ndarray:
        """Modal load of a unit eigen-curvature (reduced mode), shape (n_dofs,)."""
        return self._g_curv.copy()

    @property
    def modal_stiffness(self) -> np.ndarray:
        """Modal stiffnesses omega^2 (mass-normalised; reduced mode), shape (n_dofs,)."""
        return self._omega ** 2

    def modal_step(self, dt_s: float, scheme: str = 'backward_euler'
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Update per mode at step ``dt_s``: ``(pq, pv, inv_s)``.

        ``q_next = pq q + pv q_dot + inv_s (g_k k + modal force)``. Backward Euler: the
        loads at the end of the step, ``q_dot_next = (q_next - q) / dt`` (the block form of
        :meth:`discrete_system`). The implicit midpoint rule (``scheme='midpoint'``): the
        loads at the step's middle (the curvature the mean of its two ends, the contact
        force an impulse over the step), ``q_dot_next = 2 (q_next - q) / dt - q_dot``; it
        keeps the energy of an undamped strip exactly.
        """
        dt = self._check_dt(dt_s)
        if scheme not in TIME_SCHEMES:
            raise ConfigError(f'time scheme {excerpt(scheme)}; allowed: {TIME_SCHEMES}')
        w2 = self._omega ** 2
        damp = self.rayleigh_a0 + self.rayleigh_a1 * w2
        if scheme == 'midpoint':
            s = 2.0 / dt ** 2 + damp / dt + 0.5 * w2
            return (2.0 / dt ** 2 + damp / dt - 0.5 * w2) / s, (2.0 / dt) / s, 1.0 / s
        s = 1.0 / dt ** 2 + damp / dt + w2
        return (1.0 / dt ** 2 + damp / dt) / s, (1.0 / dt) / s, 1.0 / s

    def _full_system(self, dt: float) -> tuple[Any, ...]:
        cached = self._systems.get(dt)
        if cached is not None:
            return cached
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        # history load M (u/dt^2 + v/dt) + C u/dt as one sparse map of the state [u, v]
        hist = sp.hstack([self._mff / dt ** 2 + self._cff / dt, self._mff / dt]).tocsr()
        step = (self._mff / dt ** 2 + self._cff / dt + self._kff).tocsc()
        lu = spla.splu(step)  # COLAMD ordering: the smallest factor of those SuperLU offers
        z_k = lu.solve(self._f_curv)
        z_f = lu.solve(self._c_full)
        entry = (lu, hist, z_k, z_f, float(self._c_full @ z_f))
        self._systems[dt] = entry
        return entry

    def new_state(self, n_strips: int) -> np.ndarray:
        """Return a zero (undeformed, at rest) state of shape ``(n_strips, n_state)``."""
        if isinstance(n_strips, bool) or not isinstance(n_strips, (int, np.integer)) \
                or n_strips < 1:
            raise SimulationError(f'n_strips = {excerpt(n_strips)} must be a positive integer')
        return np.zeros((int(n_strips), self.n_state))

    def _check_state(self, state: np.ndarray) -> np.ndarray:
        st = state if type(state) is np.ndarray and state.dtype == np.float64 \
            else np.asarray(state, dtype=float)
        if st.ndim != 2 or st.shape[1] != self.n_state:
            raise SimulationError(
                f'state has shape {st.shape}, expected (n_strips, {self.n_state})')
        return st

    def begin_step(self, state: np.ndarray, dt_s: float,
                   curvature_1pm: float | np.ndarray) -> tuple[np.ndarray, float]:
        """Predict the end-of-step tip deflections with zero tip force.

        Returns ``(tip_free_m (n_strips,), tip_compliance_m_per_n)``: the tip deflection at
        the end of the step is ``tip_free + compliance * F`` for a tip force ``F`` applied
        at the end of the step (pass that ``F`` to :meth:`end_step`).
        """
        st = self._check_state(state)
        dt = self._check_dt(dt_s)
        k = np.asarray(curvature_1pm, dtype=float)
        if self.mode == 'reduced':
            entry = self._systems.get(dt)
            if entry is None:
                self.discrete_system(dt)
                entry = self._systems[dt]
            return st @ entry.tip_from_state + k * entry.tip_from_curvature, entry.compliance
        lu, hmap, z_k, z_f, comp = self._full_system(dt)
        hist = lu.solve(hmap @ np.ascontiguousarray(st.T))
        self._last = (st.copy(), dt, hist)
        u_pred = hist + np.outer(z_k, np.broadcast_to(k, (st.shape[0],)))
        return self._c_full @ u_pred, comp

    def end_step(self, state: np.ndarray, dt_s: float, curvature_1pm: float | np.ndarray,
                 tip_force_n: float | np.ndarray) -> np.ndarray:
        """Advance one step with curvature and tip force at the end of the step; new state."""
        st = self._check_state(state)
        dt = self._check_dt(dt_s)
        k = np.asarray(curvature_1pm, dtype=float)
        f = np.asarray(tip_force_n, dtype=float)
        if self.mode == 'reduced':
            entry = self._systems.get(dt)
            if entry is None:
                self.discrete_system(dt)
                entry = self._systems[dt]
            n = self.n_state
            x = np.empty((st.shape[0], n + 2))
            x[:, :n] = st
            x[:, n] = k
            x[:, n + 1] = f
            new = x @ entry.update_t
        else:
            lu, hmap, z_k, z_f, _ = self._full_system(dt)
            nf = self.n_dofs
            last = self._last
            if last is not None and last[1] == dt and last[0].shape == st.shape \
                    and np.array_equal(last[0], st):
                hist = last[2]
            else:
                hist = lu.solve(hmap @ np.ascontiguousarray(st.T))
            n = st.shape[0]
            u_new = (hist + np.outer(z_k, np.broadcast_to(k, (n,)))
                     + np.outer(z_f, np.broadcast_to(f, (n,)))).T
            new = np.empty_like(st)
            new[:, :nf] = u_new
            new[:, nf:] = (u_new - st[:, :nf]) / dt
            self._last = None
        if not math.isfinite(float(new.sum())):
            raise SimulationError('strip state became non-finite (check curvature and force)')
        return new

    # ------------------------------------------------------------------ outputs

    def tip_deflection(self, state: np.ndarray) -> np.ndarray:
        """Tip deflection (m) of each strip, shape ``(n_strips,)``."""
        st = self._check_state(state)
        if self.mode == 'reduced':
            return st[:, :self.n_dofs] @ self._c_red
        return st[:, :self.n_dofs] @ self._c_full

    def static_state(self, curvature_1pm: float | np.ndarray = 0.0,
                     tip_force_n: float | np.ndarray = 0.0, n_strips: int = 1) -> np.ndarray:
        """Return the static equilibrium state (velocities zero) under constant loads."""
        st = self.new_state(n_strips)
        k = np.broadcast_to(np.asarray(curvature_1pm, dtype=float), (n_strips,))
        f = np.broadcast_to(np.asarray(tip_force_n, dtype=float), (n_strips,))
        if self.mode == 'reduced':
            w2 = self._omega ** 2
            st[:, :self.n_dofs] = (np.outer(k, self._g_curv) + np.outer(f, self._c_red)) / w2
        else:
            for i in range(n_strips):
                st[i, :self.n_dofs] = self._fem.solve_free(k[i] * self._f_curv
                                                           + f[i] * self._c_full)
        return st

    def surface_vertices(self, state_row: np.ndarray) -> np.ndarray:
        """Deformed boundary vertices ``(n_vertices, 3)`` of one strip, in the strip frame.

        Faces (for rendering) are :attr:`surface_faces` (quads for hexahedra, triangles
        for tetrahedra), indices into these vertices.
        """
        row = np.asarray(state_row, dtype=float)
        if row.shape != (self.n_state,):
            raise SimulationError(f'state_row has shape {row.shape}, expected ({self.n_state},)')
        if self.mode == 'reduced':
            disp = self._surface_modes @ row[:self.n_dofs]
        else:
            disp = np.zeros(self._surf_index.size)
            ok = self._surf_index >= 0
            disp[ok] = row[self._surf_index[ok]]
        return self._surface_ref + disp.reshape(-1, 3)
