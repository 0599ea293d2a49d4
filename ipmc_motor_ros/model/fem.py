"""Finite-element mechanics of the IPMC strips and the rotor (scikit-fem, no ROS).

Strip local frame (binding for the motor layer): x along the length from the clamped root
(x = 0) to the tip (x = L); y along the width (the rotor axis); z through the thickness,
``-h..h`` with ``h`` the half thickness. Bending is in the x-z plane.

Loads, all linear (small deflection):

- eigen-curvature ``k`` (1/m) by the thermal analogy: eigenstrain ``eps0_xx = -k z``, so
  positive ``k`` bends the tip towards +z and the stress-free shape is ``w = k x^2 / 2``;
- tip force ``F`` (N) along +z, applied as a uniform traction ``F / A`` on the tip face;
- (tests only) end moment ``M`` (N m), a linear traction ``t_x = -M z / J`` on the tip face.

Tip deflection is the area mean of ``u_z`` over the tip face (x = L). It is the
work-conjugate of the uniform tip traction, so the tip compliance ``c^T K^-1 c`` is
symmetric and positive; in bending it equals the mid-line value to within the
through-thickness variation of ``u_z`` (negligible here, below 1e-6 relative).

Elements: quadratic hexahedra (27-node ``ElementHex2``) with an explicit 3x3x3 Gauss rule
(``intorder=4``, exact for the mass and, on the affine box cells, the stiffness), quadratic
tetrahedra (``ElementTetP2``, ``intorder=4``) and linear tetrahedra (``ElementTetP1``,
``intorder=2``). Linear tetrahedra lock in a 180 um strip; the ``paper`` resolution
reproduces the paper's Table 5 mesh size (588 nodes, 1476 linear tets, paper: 578 / 1479)
to show that error.

The rotor (Table 4): a ring (or a hub with a shaft bore) of inner/outer diameter and axial
thickness, with ``n_teeth`` rectangular radial teeth standing on its outer surface, meshed
with trilinear hexahedra built in code (the teeth share nodes with the ring). Its mass and
polar moment of inertia are integrated over the mesh. Rotor frame: axis along z, tooth k at
angle ``2 pi k / n_teeth`` from +x, mid-plane at z = 0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from .errors import ConfigError, SimulationError
from .limits import N_TEETH_RANGE, POISSON_RATIO_RANGE

if TYPE_CHECKING:  # scipy is imported lazily: loading a cached reduced model needs none
    import scipy.sparse as sp

# Cantilever first-mode eigenvalue beta_1 L (clamped-free Euler-Bernoulli beam).
BETA1_L = 1.8751040687119611


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class StripGeometry:
    """Dimensions of one IPMC strip: length along the strip, width, full thickness.

    The one strip-geometry class (the circuit model's and the FEM's); the paper's Table 2
    samples are in ``config/models/actuator.yaml``.
    """

    length_m: float
    width_m: float
    thickness_m: float

    def __post_init__(self) -> None:
        for name in ('length_m', 'width_m', 'thickness_m'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f'StripGeometry.{name} = {value!r} must be finite and > 0')

    @property
    def half_thickness_m(self) -> float:
        """Half thickness ``h`` (the paper's h, 90 um for 180 um strips)."""
        return 0.5 * self.thickness_m

    @property
    def electrode_area_m2(self) -> float:
        """Electrode area ``W L`` (it scales the capacitances C1 and Ca)."""
        return self.width_m * self.length_m

    @property
    def cross_section_area_m2(self) -> float:
        """Cross-section area ``W * 2h``."""
        return self.width_m * self.thickness_m

    @property
    def second_moment_m4(self) -> float:
        """Second moment of area about the width axis, ``J = W (2h)^3 / 12 = 2/3 W h^3``."""
        return self.width_m * self.thickness_m ** 3 / 12.0


@dataclass(frozen=True)
class StripMaterial:
    """Linear elastic material of the strip (Ye of Table 1; nu and rho are assumptions).

    Values: Ye in ``config/models/actuator.yaml``, nu and rho in ``mechanics.yaml``.
    """

    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    def __post_init__(self) -> None:
        e, nu, rho = self.youngs_modulus_pa, self.poisson_ratio, self.density_kg_m3
        if not (math.isfinite(e) and e > 0):
            raise ConfigError(f'StripMaterial.youngs_modulus_pa = {e!r} must be finite and > 0')
        lo, hi = POISSON_RATIO_RANGE
        if not (math.isfinite(nu) and lo <= nu <= hi):
            raise ConfigError(f'StripMaterial.poisson_ratio = {nu!r} is out of range '
                              f'[{lo}, {hi}]')
        if not (math.isfinite(rho) and rho > 0):
            raise ConfigError(f'StripMaterial.density_kg_m3 = {rho!r} must be finite and > 0')

    def lame(self) -> tuple[float, float]:
        """Return the Lame parameters (lambda, mu) in Pa."""
        e, nu = self.youngs_modulus_pa, self.poisson_ratio
        return e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)), e / (2.0 * (1.0 + nu))


@dataclass(frozen=True)
class RotorGeometry:
    """Rotor ring (or hub) with rectangular radial teeth.

    Values: each motor YAML's ``rotor:`` (Table 4's ring in ``paper_literal.yaml``).
    """

    inner_diameter_m: float
    outer_diameter_m: float
    thickness_m: float
    tooth_height_m: float
    tooth_length_m: float
    n_teeth: int
    density_kg_m3: float

    def __post_init__(self) -> None:
        for name in ('inner_diameter_m', 'outer_diameter_m', 'thickness_m', 'tooth_height_m',
                     'tooth_length_m', 'density_kg_m3'):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f'RotorGeometry.{name} = {value!r} must be finite and > 0')
        if self.outer_diameter_m <= self.inner_diameter_m:
            raise ConfigError(
                f'RotorGeometry.outer_diameter_m = {self.outer_diameter_m!r} must exceed '
                f'inner_diameter_m = {self.inner_diameter_m!r}')
        if self.tooth_length_m >= self.outer_diameter_m:
            raise ConfigError(
                f'RotorGeometry.tooth_length_m = {self.tooth_length_m!r} must be below the '
                f'outer diameter {self.outer_diameter_m!r}')
        # (0 is a plain ring, a geometry the FEM meshes; a motor needs at least one tooth:
        # limits.N_TEETH_RANGE, checked where a motor is configured)
        top = N_TEETH_RANGE[1]
        if not isinstance(self.n_teeth, int) or isinstance(self.n_teeth, bool) \
                or not 0 <= self.n_teeth <= top:
            raise ConfigError(f'RotorGeometry.n_teeth = {self.n_teeth!r} is out of range '
                              f'[0, {top}]')
        if self.n_teeth > 1:
            half = math.asin(self.tooth_length_m / self.outer_diameter_m)
            if 2 * half >= 2 * math.pi / self.n_teeth:
                raise ConfigError(
                    f'RotorGeometry: {self.n_teeth} teeth of length {self.tooth_length_m!r} m '
                    'overlap on the ring')

    @property
    def inner_radius_m(self) -> float:
        """Radius of the bore."""
        return 0.5 * self.inner_diameter_m

    @property
    def outer_radius_m(self) -> float:
        """Radius of the ring's outer surface (the teeth stand on it)."""
        return 0.5 * self.outer_diameter_m

    @property
    def tooth_tip_radius_m(self) -> float:
        """Radius of the teeth's flat outer faces (the tooth radius the strips touch)."""
        return self.outer_radius_m + self.tooth_height_m

    @property
    def tooth_half_angle_rad(self) -> float:
        """Half the angle the tooth base spans on the outer circle."""
        return math.asin(0.5 * self.tooth_length_m / self.outer_radius_m)


# --------------------------------------------------------------------------- resolutions

ELEMENTS = ('hex2', 'tet2', 'tet1')
_DEFAULT_INTORDER = {'hex2': 4, 'tet2': 4, 'tet1': 2}


@dataclass(frozen=True)
class Resolution:
    """Strip mesh resolution: element kind and cells along length, width and thickness.

    ``hex2``: 27-node quadratic hexahedra; ``tet2``/``tet1``: quadratic/linear tetrahedra
    (6 per box cell). ``intorder`` is the polynomial degree the Gauss rule integrates
    exactly (``None``: 4 for the quadratic elements, 2 for linear tets).
    """

    element: str
    nx: int
    ny: int
    nz: int
    intorder: int | None = None

    def __post_init__(self) -> None:
        if self.element not in ELEMENTS:
            raise ConfigError(f'Resolution.element = {self.element!r}; allowed: {ELEMENTS}')
        for name in ('nx', 'ny', 'nz'):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not 1 <= value <= 4096:
                raise ConfigError(f'Resolution.{name} = {value!r} is out of range [1, 4096]')
        if self.intorder is not None and not (isinstance(self.intorder, int)
                                              and 1 <= self.intorder <= 12):
            raise ConfigError(f'Resolution.intorder = {self.intorder!r} is out of range [1, 12]')

    @property
    def quadrature_order(self) -> int:
        """The quadrature order actually used."""
        return _DEFAULT_INTORDER[self.element] if self.intorder is None else self.intorder


#: Named strip resolutions. ``paper`` is the size of the paper's Table 5 mesh (linear tets,
#: 588 nodes / 1476 elements against 578 / 1479); ``default`` is what the simulator uses.
RESOLUTIONS: dict[str, Resolution] = {
    'paper': Resolution('tet1', 41, 6, 1),
    'coarse': Resolution('hex2', 8, 1, 1),
    'default': Resolution('hex2', 24, 2, 1),
    'fine': Resolution('hex2', 48, 4, 2),
    'reference': Resolution('hex2', 96, 4, 2),
}


def get_resolution(resolution: str | Resolution) -> Resolution:
    """Return the :class:`Resolution` for a name of :data:`RESOLUTIONS` (or pass one through)."""
    if isinstance(resolution, Resolution):
        return resolution
    if resolution not in RESOLUTIONS:
        raise ConfigError(
            f'resolution = {resolution!r} is unknown; allowed: {sorted(RESOLUTIONS)}')
    return RESOLUTIONS[resolution]


# --------------------------------------------------------------------------- analytic


def cantilever_tip_compliance_m_per_n(geometry: StripGeometry, material: StripMaterial) -> float:
    """Euler-Bernoulli tip compliance ``L^3 / (3 E J)``."""
    return geometry.length_m ** 3 / (3.0 * material.youngs_modulus_pa * geometry.second_moment_m4)


def cantilever_tip_per_moment_m_per_nm(geometry: StripGeometry, material: StripMaterial) -> float:
    """Euler-Bernoulli tip deflection per end moment ``L^2 / (2 E J)``."""
    return geometry.length_m ** 2 / (2.0 * material.youngs_modulus_pa * geometry.second_moment_m4)


def cantilever_first_frequency_hz(geometry: StripGeometry, material: StripMaterial) -> float:
    """Euler-Bernoulli first bending frequency ``(1.8751^2 / 2 pi) sqrt(E J / (rho A L^4))``."""
    ej = material.youngs_modulus_pa * geometry.second_moment_m4
    rho_a = material.density_kg_m3 * geometry.cross_section_area_m2
    return BETA1_L ** 2 / (2.0 * math.pi) * math.sqrt(ej / (rho_a * geometry.length_m ** 4))


# --------------------------------------------------------------------------- strip FEM


def strip_mesh(geometry: StripGeometry, resolution: str | Resolution) -> Any:
    """Build the structured box mesh of a strip (MeshHex for hex2, MeshTet otherwise)."""
    from skfem import MeshHex, MeshTet

    res = get_resolution(resolution)
    h = geometry.half_thickness_m
    x = np.linspace(0.0, geometry.length_m, res.nx + 1)
    y = np.linspace(-0.5 * geometry.width_m, 0.5 * geometry.width_m, res.ny + 1)
    z = np.linspace(-h, h, res.nz + 1)
    cls = MeshHex if res.element == 'hex2' else MeshTet
    return cls.init_tensor(x, y, z)


def _element(kind: str) -> Any:
    from skfem import ElementHex2, ElementTetP1, ElementTetP2, ElementVector

    base = {'hex2': ElementHex2, 'tet2': ElementTetP2, 'tet1': ElementTetP1}[kind]()
    return ElementVector(base)


@dataclass
class StripFEM:
    """An assembled strip: sparse K and M on all DOFs, load and output vectors, clamp split.

    ``f_curvature`` is the load of a unit eigen-curvature (1/m), ``c_tip`` the tip output
    (area mean of ``u_z`` over the tip face) and, equally, the load of a unit tip force.
    ``free`` / ``clamped`` index the DOFs; ``surface_nodes`` are the mesh vertices on the
    boundary, ``surface_dofs`` their (3, n) displacement DOFs and ``surface_faces`` the
    boundary facets as indices into ``surface_nodes``.
    """

    geometry: StripGeometry
    material: StripMaterial
    resolution: Resolution
    mesh: Any
    basis: Any
    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    f_curvature: np.ndarray
    c_tip: np.ndarray
    free: np.ndarray
    clamped: np.ndarray
    surface_nodes: np.ndarray
    surface_dofs: np.ndarray
    surface_faces: np.ndarray
    stats: dict[str, int] = field(default_factory=dict)
    _lu: Any = None
    _kff: Any = None

    @property
    def kff(self) -> sp.csc_matrix:
        """Stiffness on the free DOFs."""
        return self.stiffness[self.free][:, self.free].tocsc()

    @property
    def mff(self) -> sp.csc_matrix:
        """Mass on the free DOFs."""
        return self.mass[self.free][:, self.free].tocsc()

    def _factor(self) -> Any:
        if self._lu is None:
            import scipy.sparse.linalg as spla

            self._lu = spla.splu(self._kff_cached())
        return self._lu

    def end_moment_load(self) -> np.ndarray:
        """Load vector of a unit end moment (N m): traction ``t_x = -z / J`` on the tip face."""
        from skfem import LinearForm

        jm = self.geometry.second_moment_m4

        @LinearForm
        def moment(v: Any, w: Any) -> Any:
            return -w.x[2] / jm * v[0]

        return np.asarray(moment.assemble(self._tip_facet_basis()), dtype=float)

    def _tip_facet_basis(self) -> Any:
        from skfem import FacetBasis

        length = self.geometry.length_m
        facets = self.mesh.facets_satisfying(lambda x: np.isclose(x[0], length))
        return FacetBasis(self.mesh, self.basis.elem, facets=facets,
                          intorder=self.resolution.quadrature_order)

    def solve_free(self, load_free: np.ndarray) -> np.ndarray:
        """Solve ``K_ff u = load_free`` with one step of iterative refinement."""
        lu = self._factor()
        kff = self._kff_cached()
        b = np.asarray(load_free, dtype=float)
        u = np.asarray(lu.solve(b), dtype=float)
        return np.asarray(u + lu.solve(b - kff @ u), dtype=float)

    def _kff_cached(self) -> Any:
        if self._kff is None:
            self._kff = self.kff
        return self._kff

    def solve_static(self, load: np.ndarray) -> np.ndarray:
        """Solve ``K u = load`` with the root clamped; return ``u`` on all DOFs."""
        u = np.zeros(self.basis.N)
        u[self.free] = self.solve_free(np.asarray(load, dtype=float)[self.free])
        return u

    def static_solution(self, curvature_1pm: float = 0.0, tip_force_n: float = 0.0,
                        end_moment_nm: float = 0.0) -> np.ndarray:
        """Return the static displacement (all DOFs) under the three loads combined."""
        load = curvature_1pm * self.f_curvature + tip_force_n * self.c_tip
        if end_moment_nm:
            load = load + end_moment_nm * self.end_moment_load()
        return self.solve_static(load)

    def tip_deflection(self, u: np.ndarray) -> float:
        """Tip deflection (m): area mean of ``u_z`` over the tip face."""
        return float(self.c_tip @ u)

    def midline_deflection(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (x, u_z) at the DOF locations on the centre line y = 0, z = 0, sorted by x."""
        zdofs = self.basis.split_indices()[2]
        loc = self.basis.doflocs[:, zdofs]
        scale = self.geometry.thickness_m * 1e-6
        on = (np.abs(loc[1]) < scale) & (np.abs(loc[2]) < scale)
        if not np.any(on):
            raise SimulationError(
                f'resolution {self.resolution} has no DOF on the centre line y = 0, z = 0')
        order = np.argsort(loc[0, on])
        return loc[0, on][order], u[zdofs[on]][order]

    def midline_stations(self) -> np.ndarray:
        """Return the x positions (m) of the mid-line sampling stations, clamp to tip.

        The element boundaries and mid-points along the length (``2 nx + 1`` stations): for
        the quadratic hexahedra the width-averaged mid-plane deflection is exactly quadratic
        in x between three consecutive stations, so :func:`midline_interpolation` of the
        station values reproduces the FEM field at any x.
        """
        nx = self.resolution.nx
        return np.linspace(0.0, self.geometry.length_m, 2 * nx + 1)

    def midline_functionals(self) -> sp.csr_matrix:
        """Return the (n_stations, N) map from DOFs to the mid-line lateral deflection.

        Row i is the width average of ``u_z`` on the mid-plane ``z = 0`` at
        ``midline_stations()[i]`` (Gauss points per width cell, exact for the quadratic
        elements). Its transpose is, equally, the load of a unit lateral force spread evenly
        over the width at that station (a line contact across the strip).
        """
        import scipy.sparse as sp
        from skfem import Basis

        res = self.resolution
        base = {'hex2': 'ElementHex2', 'tet2': 'ElementTetP2', 'tet1': 'ElementTetP1'}
        import skfem

        scalar = Basis(self.mesh, getattr(skfem, base[res.element])(), intorder=2)
        zdofs = self.basis.split_indices()[2]
        width = self.geometry.width_m
        gy, gw = np.polynomial.legendre.leggauss(3)
        edges = np.linspace(-0.5 * width, 0.5 * width, res.ny + 1)
        ys = np.concatenate([0.5 * (a + b) + 0.5 * (b - a) * gy
                             for a, b in zip(edges[:-1], edges[1:])])
        ws = np.concatenate([0.5 * (b - a) * gw for a, b in zip(edges[:-1], edges[1:])]) / width
        xs = self.midline_stations()
        # probe just inside the strip at the clamp and the tip (a point on the boundary
        # may be located in no element)
        eps = 1e-9 * self.geometry.length_m
        xp = np.clip(xs, eps, self.geometry.length_m - eps)
        pts = np.array([(x, y, 0.0) for x in xp for y in ys]).T
        probes = scalar.probes(pts).tocsr()
        weights = sp.kron(sp.eye(xs.size), sp.csr_matrix(ws[None, :]))
        rows = (weights @ probes).tocoo()
        return sp.csr_matrix((rows.data, (rows.row, zdofs[rows.col])),
                             shape=(xs.size, self.basis.N))

    def modes(self, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
        """Return the lowest eigenpairs: (angular frequencies rad/s, M-normalised vectors)."""
        if not 1 <= n_modes < self.free.size:
            raise ConfigError(f'n_modes = {n_modes!r} is out of range [1, {self.free.size - 1}]')
        import scipy.sparse.linalg as spla

        kff, mff = self.kff, self.mff
        # Shift-invert about zero on a scaled problem (K ~ 1e4, M ~ 1e-9 in SI units).
        scale = float(kff.diagonal().mean() / mff.diagonal().mean())
        vals, vecs = spla.eigsh(kff, k=n_modes, M=mff * scale, sigma=0.0, which='LM')
        vals = vals * scale
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
        norms = np.sqrt(np.einsum('ij,ij->j', vecs, mff @ vecs))
        vecs = vecs / norms
        return np.sqrt(np.maximum(vals, 0.0)), vecs

    def first_frequency_hz(self) -> float:
        """First natural frequency (Hz) of the clamped strip."""
        omega, _ = self.modes(1)
        return float(omega[0] / (2.0 * math.pi))


def midline_interpolation(stations_m: np.ndarray, x_m: np.ndarray,
                          derivative: int = 0) -> np.ndarray:
    """Return the (len(x), len(stations)) quadratic Lagrange weights on the mid-line stations.

    ``stations_m`` are ``2 nx + 1`` equally spaced stations (:meth:`StripFEM.midline_stations`);
    element e spans stations 2e, 2e + 1, 2e + 2. ``x_m`` must lie in [0, L]. ``derivative``
    1 or 2: the weights of the first or second derivative along x (the slope is linear and
    the second derivative constant inside an element; at an element edge, the element
    above it, the last element at x = L).
    """
    if derivative not in (0, 1, 2):
        raise SimulationError(f'derivative = {derivative!r}: expected 0, 1 or 2')
    st = np.asarray(stations_m, dtype=float)
    x = np.atleast_1d(np.asarray(x_m, dtype=float))
    n_el = (st.size - 1) // 2
    if st.size < 3 or st.size % 2 == 0:
        raise SimulationError(f'{st.size} mid-line stations: expected an odd number >= 3')
    length = st[-1]
    if np.any(x < -1e-12 * length) or np.any(x > length * (1 + 1e-12)):
        raise SimulationError(f'mid-line positions must lie in [0, {length}] m')
    he = length / n_el
    e = np.clip(np.floor(x / he).astype(int), 0, n_el - 1)
    xi = 2.0 * (x - e * he) / he - 1.0          # [-1, 1] across the element
    out = np.zeros((x.size, st.size))
    rows = np.arange(x.size)
    if derivative == 0:
        w = (0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0))
    elif derivative == 1:
        w = (xi - 0.5, -2.0 * xi, xi + 0.5)
    else:
        one = np.ones_like(xi)
        w = (one, -2.0 * one, one)
    scale = (2.0 / he) ** derivative            # d xi / dx = 2 / he
    for a in range(3):
        out[rows, 2 * e + a] = scale * w[a]
    return out


def _mesh_stats(res: Resolution, mesh: Any, basis: Any, n_free: int) -> dict[str, int]:
    return {
        'nodes': int(basis.N // 3),
        'vertices': int(mesh.nvertices),
        'elements': int(mesh.nelements),
        'dofs': int(basis.N),
        'free_dofs': int(n_free),
        'quadrature_order': int(res.quadrature_order),
    }


def assemble_elasticity(basis: Any, lam: float, mu: float, rho: float,
                        chunk: int = 256) -> tuple[sp.csr_matrix, sp.csr_matrix, np.ndarray]:
    """Assemble stiffness, consistent mass and the unit eigen-curvature load on ``basis``.

    Vectorised over elements (batched dense products on the basis values skfem evaluates
    at the quadrature points of ``basis``, i.e. at its explicit ``intorder``); it gives the
    same matrices as ``skfem.models.elasticity.linear_elasticity`` and a ``rho u.v`` mass
    form, about 20x faster for 27-node hexahedra (skfem loops over basis pairs in Python).
    The load is ``int sigma0 : eps(v)`` with ``sigma0 = C : eps0``, ``eps0 = -z e_x e_x``.
    """
    import scipy.sparse as sp

    nloc = len(basis.basis)
    nel = basis.nelems
    xq = np.asarray(basis.global_coordinates())  # (3, nel, nq)
    dx = basis.dx  # (nel, nq), quadrature weights times |det J|
    edofs = basis.element_dofs  # (nloc, nel)
    k_data = np.empty((nel, nloc, nloc))
    m_data = np.empty((nel, nloc, nloc))
    f_data = np.empty((nel, nloc))
    for lo in range(0, nel, chunk):
        hi = min(nel, lo + chunk)
        grads = np.stack([basis.basis[i][0].grad[:, :, lo:hi] for i in range(nloc)])
        vals = np.stack([np.asarray(basis.basis[i][0])[:, lo:hi] for i in range(nloc)])
        # grads: (nloc, 3, 3, e, q); vals: (nloc, 3, e, q)
        eps = 0.5 * (grads + grads.transpose(0, 2, 1, 3, 4))
        tr = eps[:, 0, 0] + eps[:, 1, 1] + eps[:, 2, 2]  # (nloc, e, q)
        w = dx[lo:hi]  # (e, q); may hold negative weights (some simplex rules)
        ne, nq = w.shape
        e_cells = eps.transpose(3, 0, 1, 2, 4).reshape(ne, nloc, 9, nq)
        t_cells = tr.transpose(1, 0, 2)  # (e, nloc, q)
        v_cells = vals.transpose(2, 0, 1, 3)  # (e, nloc, 3, q)
        ew = (e_cells * w[:, None, None, :]).reshape(ne, nloc, 9 * nq)
        tw = t_cells * w[:, None, :]
        vw = (v_cells * w[:, None, None, :]).reshape(ne, nloc, 3 * nq)
        k_data[lo:hi] = (2.0 * mu) * (ew @ e_cells.reshape(ne, nloc, 9 * nq).transpose(0, 2, 1)) \
            + lam * (tw @ t_cells.transpose(0, 2, 1))
        m_data[lo:hi] = rho * (vw @ v_cells.reshape(ne, nloc, 3 * nq).transpose(0, 2, 1))
        load = -xq[2, lo:hi] * dx[lo:hi] * (lam * tr + 2.0 * mu * eps[:, 0, 0])
        f_data[lo:hi] = load.sum(axis=-1).T
    rows = np.broadcast_to(edofs.T[:, :, None], (nel, nloc, nloc)).ravel()
    cols = np.broadcast_to(edofs.T[:, None, :], (nel, nloc, nloc)).ravel()
    shape = (basis.N, basis.N)
    stiffness = sp.coo_matrix((k_data.ravel(), (rows, cols)), shape=shape).tocsr()
    mass = sp.coo_matrix((m_data.ravel(), (rows, cols)), shape=shape).tocsr()
    f_curvature = np.bincount(edofs.T.ravel(), weights=f_data.ravel(), minlength=basis.N)
    return stiffness, mass, f_curvature


def assemble_strip(geometry: StripGeometry, material: StripMaterial,
                   resolution: str | Resolution = 'default') -> StripFEM:
    """Mesh and assemble one strip: stiffness, consistent mass, loads, clamp at x = 0."""
    from skfem import Basis, FacetBasis, LinearForm

    res = get_resolution(resolution)
    mesh = strip_mesh(geometry, res)
    elem = _element(res.element)
    basis = Basis(mesh, elem, intorder=res.quadrature_order)
    lam, mu = material.lame()
    stiffness, mass, f_curvature = assemble_elasticity(basis, lam, mu,
                                                       material.density_kg_m3)

    length = geometry.length_m
    tip_facets = mesh.facets_satisfying(lambda x: np.isclose(x[0], length))
    fb = FacetBasis(mesh, elem, facets=tip_facets, intorder=res.quadrature_order)
    area = geometry.cross_section_area_m2

    @LinearForm
    def tip_mean(v: Any, w: Any) -> Any:
        return v[2] / area

    c_tip = tip_mean.assemble(fb)

    clamped = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    clamped = np.unique(clamped.astype(np.int64))
    free = np.setdiff1d(np.arange(basis.N), clamped)

    bfacets = mesh.boundary_facets()
    faces = mesh.facets[:, bfacets]
    snodes = np.unique(faces)
    remap = -np.ones(mesh.nvertices, dtype=np.int64)
    remap[snodes] = np.arange(snodes.size)
    surface_faces = remap[faces].T.copy()
    surface_dofs = basis.nodal_dofs[:, snodes].astype(np.int64)

    fem = StripFEM(geometry=geometry, material=material, resolution=res, mesh=mesh,
                   basis=basis, stiffness=stiffness, mass=mass, f_curvature=f_curvature,
                   c_tip=c_tip, free=free, clamped=clamped, surface_nodes=snodes,
                   surface_dofs=surface_dofs, surface_faces=surface_faces)
    fem.stats = _mesh_stats(res, mesh, basis, free.size)
    return fem


def mesh_stats(geometry: StripGeometry,
               resolution: str | Resolution = 'default') -> dict[str, int]:
    """Nodes, vertices, elements, DOFs (all and free) of a strip resolution, without assembly."""
    from skfem import Basis

    res = get_resolution(resolution)
    mesh = strip_mesh(geometry, res)
    basis = Basis(mesh, _element(res.element), intorder=1)
    clamped = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    return _mesh_stats(res, mesh, basis, basis.N - np.unique(clamped).size)


# --------------------------------------------------------------------------- rotor


@dataclass(frozen=True)
class RotorMassProperties:
    """Volume (m^3), mass (kg) and polar moment of inertia about the rotor axis (kg m^2).

    ``transverse_inertia_kg_m2``: the moments about the rotor frame's x and y axes through
    the centre (Ixx, Iyy; what a URDF's inertia tensor needs besides Izz, the polar one),
    NaN where they were not integrated.
    """

    volume_m3: float
    mass_kg: float
    polar_inertia_kg_m2: float
    stats: Mapping[str, int] = field(default_factory=dict)
    transverse_inertia_kg_m2: tuple[float, float] = (math.nan, math.nan)


def _tooth_section(radius: float, height: float, length: float) -> tuple[float, float]:
    """Exact area and polar second moment (about the ring centre) of one tooth cross-section.

    The tooth is the region ``|t| <= l/2``, ``sqrt(R^2 - t^2) <= s <= R + h`` (s radial,
    t tangential): a rectangle whose base follows the ring's outer circle.
    """
    a = 0.5 * length
    top = radius + height
    r2 = radius * radius
    root = math.sqrt(r2 - a * a)
    asn = math.asin(a / radius)
    # integrals over t in [-a, a] of s0, s0^3 and t^2 s0 with s0 = sqrt(R^2 - t^2)
    i_s0 = a * root + r2 * asn
    i_s03 = 2.0 * (a * (5.0 * r2 - 2.0 * a * a) * root / 8.0 + 3.0 * r2 * r2 * asn / 8.0)
    i_t2s0 = 2.0 * (a * (2.0 * a * a - r2) * root / 8.0 + r2 * r2 * asn / 8.0)
    area = 2.0 * a * top - i_s0
    polar = (2.0 * a * top ** 3 - i_s03) / 3.0 + (2.0 * a ** 3 / 3.0) * top - i_t2s0
    return area, polar


def rotor_analytic_mass_properties(geometry: RotorGeometry) -> RotorMassProperties:
    """Closed-form mass properties: ring ``pi (Ro^2 - Ri^2) t`` plus the exact tooth sections."""
    g = geometry
    ri, ro, t = g.inner_radius_m, g.outer_radius_m, g.thickness_m
    area = math.pi * (ro ** 2 - ri ** 2)
    polar = 0.5 * math.pi * (ro ** 4 - ri ** 4)
    if g.n_teeth:
        ta, tp = _tooth_section(ro, g.tooth_height_m, g.tooth_length_m)
        area += g.n_teeth * ta
        polar += g.n_teeth * tp
    vol = area * t
    return RotorMassProperties(vol, g.density_kg_m3 * vol, g.density_kg_m3 * polar * t)


def _hex_block(nr: int, nt: int, nz: int) -> np.ndarray:
    """Return the connectivity (8, n) of a structured (nr x nt x nz) block of nodes index(i, j, k).

    Node index is ``i + (nr + 1) * (j + (nt + 1) * k)``; the local ordering follows
    skfem's MeshHex reference cell with (i, j, k) read as (z, y, x) of that cell, which
    gives a positive Jacobian when (i, j, k) is a right-handed (r, theta, z) triple.
    """
    i, j, k = (g.ravel() for g in np.meshgrid(np.arange(nr), np.arange(nt), np.arange(nz),
                                              indexing='ij'))

    def idx(di: int, dj: int, dk: int) -> np.ndarray:
        return (i + di) + (nr + 1) * ((j + dj) + (nt + 1) * (k + dk))

    corners = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, 0, 1), (0, 1, 1),
               (1, 1, 1)]
    return np.array([idx(*c) for c in corners])


def rotor_mesh(geometry: RotorGeometry, *, n_theta: int = 192, n_radial: int = 2,
               n_axial: int = 2, n_tooth: int = 4) -> Any:
    """Build the rotor's trilinear hexahedral mesh (ring plus teeth, shared nodes).

    ``n_theta`` is the target number of cells around the ring; inside each tooth's span the
    ring's outer nodes are placed where the tooth's ``n_tooth`` base cells end, so the teeth
    conform to the ring.
    """
    from skfem import MeshHex

    g = geometry
    if n_theta < 8 or n_radial < 1 or n_axial < 1 or n_tooth < 1:
        raise ConfigError(
            f'rotor_mesh: n_theta = {n_theta!r} (>= 8), n_radial = {n_radial!r}, '
            f'n_axial = {n_axial!r}, n_tooth = {n_tooth!r} (>= 1) out of range')
    ri, ro, t = g.inner_radius_m, g.outer_radius_m, g.thickness_m
    a = 0.5 * g.tooth_length_m
    ts = np.linspace(-a, a, n_tooth + 1)
    tooth_angles = np.arcsin(ts / ro)
    # angular nodes: teeth spans with matched nodes, uniform gaps between them
    angles: list[float] = []
    n = max(g.n_teeth, 1)
    pitch = 2.0 * math.pi / n
    alpha = tooth_angles[-1] if g.n_teeth else 0.0
    gap = pitch - 2.0 * alpha
    n_gap = max(2, int(round(n_theta / n - (n_tooth if g.n_teeth else 0))))
    for k in range(n):
        phi = k * pitch
        if g.n_teeth:
            angles.extend(phi + tooth_angles[:-1])
        start = phi + alpha
        angles.extend(start + gap * np.arange(n_gap) / n_gap)
    theta = np.array(angles)
    nt = theta.size  # periodic: cell j spans node j .. j+1 (mod nt)
    radii = np.linspace(ri, ro, n_radial + 1)
    zs = np.linspace(-0.5 * t, 0.5 * t, n_axial + 1)

    # ring nodes (nr+1) x (nt+1) x (nz+1), with the seam duplicated then merged
    th = np.append(theta, theta[0] + 2.0 * math.pi)
    rr, tt, zz = np.meshgrid(radii, th, zs, indexing='ij')
    pts = [np.vstack([(rr * np.cos(tt)).ravel('F'), (rr * np.sin(tt)).ravel('F'),
                      zz.ravel('F')])]
    cells = [_hex_block(n_radial, nt, n_axial)]
    offset = pts[0].shape[1]
    n_tooth_radial = max(1, int(round(n_radial * g.tooth_height_m / (ro - ri))))
    for k in range(g.n_teeth):
        phi = k * pitch
        b = np.linspace(0.0, 1.0, n_tooth_radial + 1)
        bb, tb, zb = np.meshgrid(b, ts, zs, indexing='ij')
        s0 = np.sqrt(ro ** 2 - tb ** 2)
        s = (1.0 - bb) * s0 + bb * (ro + g.tooth_height_m)
        x = s * math.cos(phi) - tb * math.sin(phi)
        y = s * math.sin(phi) + tb * math.cos(phi)
        pts.append(np.vstack([x.ravel('F'), y.ravel('F'), zb.ravel('F')]))
        cells.append(_hex_block(n_tooth_radial, n_tooth, n_axial) + offset)
        offset += pts[-1].shape[1]
    p = np.hstack(pts)
    tcon = np.hstack(cells)
    # merge coincident nodes (seam and tooth bases); tolerance 1e-9 of the rotor size
    tol = 1e-9 * ro
    key = np.round(p / tol).astype(np.int64)
    _, first, inverse = np.unique(key.T, axis=0, return_index=True, return_inverse=True)
    p = p[:, first]
    tcon = inverse.ravel()[tcon]
    return MeshHex(np.ascontiguousarray(p), np.ascontiguousarray(tcon, dtype=np.int64))


def rotor_mass_properties(geometry: RotorGeometry,
                          **mesh_kwargs: int) -> RotorMassProperties:
    """Integrate volume, mass and polar inertia (about z) over :func:`rotor_mesh`."""
    from skfem import Basis, ElementHex1, Functional

    g = geometry
    mesh = rotor_mesh(g, **mesh_kwargs)
    basis = Basis(mesh, ElementHex1(), intorder=3)

    @Functional
    def one(w: Any) -> Any:
        return 1.0 + 0.0 * w.x[0]

    @Functional
    def r2(w: Any) -> Any:
        return w.x[0] ** 2 + w.x[1] ** 2

    @Functional
    def about_x(w: Any) -> Any:
        return w.x[1] ** 2 + w.x[2] ** 2

    @Functional
    def about_y(w: Any) -> Any:
        return w.x[0] ** 2 + w.x[2] ** 2

    rho = g.density_kg_m3
    vol = float(one.assemble(basis))
    polar = float(r2.assemble(basis))
    stats = {'nodes': int(mesh.nvertices), 'elements': int(mesh.nelements)}
    return RotorMassProperties(vol, rho * vol, rho * polar, stats,
                               (rho * float(about_x.assemble(basis)),
                                rho * float(about_y.assemble(basis))))


def as_dict(obj: Any) -> dict[str, Any]:
    """Dataclass to plain dict (for hashing and reports)."""
    return asdict(obj)
