"""The IPMC motor: four actuators, FEM-reduced strips, tip-tooth contact and a rigid rotor.

Planar model in the motor frame: z is the rotor axis, the rotor centre is the origin, angles
are counter-clockwise about +z. Each strip k is clamped at radius ``clamp_radius_m`` and
angle ``theta_k``; its undeformed axis ``e_k`` points at the rotor centre, turned by the tilt
``alpha_k``; its bending direction ``n_k = R(-90 deg) e_k`` (counter-clockwise, "forward"
for a radial strip). The electrical curvature ``y_k`` of eq (5) bends it by the geometric
curvature ``kappa_k = p_k y_k`` towards ``n_k``, where ``p_k = +-1`` is the mounting polarity.

One step of length h (:func:`_motor_step`, compiled):

1. Electrochemistry and curvature lag of every actuator: Heun (``actuator.heun_step``).
2. Strip mechanics: the FEM reduced model's backward-Euler update (``reduced.StripModel``)
   driven by the eigen-curvature ``kappa_k`` and the tip contact force; its linear tip
   deflection is corrected to exact arc kinematics, ``d = (1 - cos kL)/k`` and
   ``x = sin(kL)/k`` for the curvature part (large deflection), plus the linear elastic
   response to the contact force.
3. Rotor: rigid, inertia from the FEM rotor mesh, viscous friction, optional Coulomb
   friction (regularised below ``coulomb_velocity_epsilon_radps`` and treated implicitly)
   and a load torque (positive load resists positive rotation). Implicit Euler.
4. Contact: each strip tip against the flanks of the rectangular radial teeth. Unilateral
   (a tip pushes a flank, never pulls; a tip above the tooth's top radius passes over). The
   gaps at the end of the step are linear in the contact forces through the strips' one-step
   tip compliance and the rotor's implicit response, ``g = g0 + W lambda`` with
   ``W = beta a a^T + diag(C c^2)`` symmetric positive definite, so the linear
   complementarity problem ``lambda >= 0, g >= 0, lambda g = 0`` has one solution, found
   exactly by enumerating the active sets (at most 2^4). No penalty stiffness, no
   chattering. A tip that ends up inside a tooth from above (it came down on the top face)
   is not in contact and is counted as an ``over_tooth_event``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numba import njit

from . import actuator as act
from .actuator import ActuatorParams, heun_step
from .config import (
    config_dir,
    load_yaml,
    reject_unknown,
    require_float,
    require_int,
    require_mapping,
)
from .errors import ConfigError, SimulationError
from .fem import RotorGeometry, StripGeometry, rotor_mass_properties
from .reduced import MechanicsParams, StripModel, load_mechanics

# ---------------------------------------------------------------------------------------
# Configuration
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StatorGeometry:
    """Where the strips are clamped and how they are mounted."""

    clamp_radius_m: float
    actuator_angles_rad: tuple[float, ...]
    tilt_rad: tuple[float, ...]
    polarity: tuple[int, ...]

    @property
    def n_actuators(self) -> int:
        """Return the number of actuators."""
        return len(self.actuator_angles_rad)


@dataclass(frozen=True)
class RotorDynamics:
    """Rotor friction, load and initial position."""

    viscous_friction_nms: float = 0.8e-4
    coulomb_friction_nm: float = 0.0
    coulomb_velocity_epsilon_radps: float = 1e-3
    load_torque_nm: float = 0.0
    initial_angle_rad: float = 0.0


@dataclass(frozen=True)
class DriveDefaults:
    """The paper's open-loop drive (eq 7) for this configuration."""

    amplitude_v: float = 1.0
    period_s: float = 12.5
    phase_offsets_rad: tuple[float, ...] = (0.0, math.pi, math.pi, 0.0)
    max_voltage_v: float = 2.5


@dataclass(frozen=True)
class MotorConfig:
    """A complete motor: actuators, strip mechanics, rotor, stator, drive defaults."""

    name: str
    description: str
    actuator: ActuatorParams
    mechanics: MechanicsParams
    rotor: RotorGeometry
    rotor_dynamics: RotorDynamics
    stator: StatorGeometry
    drive: DriveDefaults
    time_step_s: float = 1e-3
    stage_angle_rad: float = math.pi / 2
    deviations: tuple[str, ...] = field(default_factory=tuple)
    source: str = ''

    @property
    def n_actuators(self) -> int:
        """Return the number of actuators."""
        return self.stator.n_actuators

    @property
    def strip_geometry(self) -> StripGeometry:
        """Return the FEM strip geometry of the actuator sample."""
        g = self.actuator.geometry
        return StripGeometry(g.length_m, g.width_m, g.thickness_m)


def models_dir() -> Path:
    """Return the directory of the shipped model YAML files."""
    return config_dir() / 'models'


def available_configs() -> list[str]:
    """Return the names of the shipped motor configurations."""
    return sorted(p.stem for p in models_dir().glob('*.yaml')
                  if _is_motor_yaml(p))


def _is_motor_yaml(path: Path) -> bool:
    try:
        data = load_yaml(path)
    except ConfigError:
        return False
    return 'stator' in data and 'rotor' in data


def load_motor_config(name_or_path: str | Path) -> MotorConfig:
    """Load a shipped configuration by name (``paper_stepping``) or a YAML file by path."""
    text = str(name_or_path)
    if text.endswith(('.yaml', '.yml')) or '/' in text or Path(text).is_file():
        path = Path(text)
    else:
        path = models_dir() / f'{text}.yaml'
        if not path.is_file():
            raise ConfigError(
                f'unknown motor config {text!r}; shipped: {available_configs()} '
                '(or give a path to a YAML file)')
    return config_from_mapping(load_yaml(path), base_dir=path.parent, source=str(path))


def _angles(data: Mapping[str, Any], key: str, where: str, n: int | None) -> tuple[float, ...]:
    if key not in data:
        raise ConfigError(f'{where}: missing key {key!r}')
    value = data[key]
    if isinstance(value, (int, float)) and not isinstance(value, bool) and n is not None:
        value = [value] * n
    if not isinstance(value, list) or not value:
        raise ConfigError(f'{where}.{key}: expected a list of numbers, got {value!r}')
    if n is not None and len(value) != n:
        raise ConfigError(f'{where}.{key}: expected {n} values, got {len(value)}')
    out = []
    for i, v in enumerate(value):
        out.append(math.radians(require_float({key: v}, key, f'{where}[{i}]',
                                              low=-720.0, high=720.0)))
    return tuple(out)


def _resolve(base: Path, name: str) -> Path:
    """Find a referenced YAML next to the referring file, else among the shipped models."""
    p = Path(name).expanduser()
    if p.is_absolute():
        return p
    if (base / p).is_file():
        return base / p
    return models_dir() / p


def config_from_mapping(data: Mapping[str, Any], base_dir: Path | None = None,
                        source: str = '') -> MotorConfig:
    """Build a validated :class:`MotorConfig` from a parsed motor YAML mapping."""
    base = base_dir or models_dir()
    where = Path(source).name or 'motor'
    reject_unknown(data, {'name', 'description', 'actuator', 'mechanics', 'rotor', 'stator',
                          'physics', 'drive', 'deviations'}, where)
    name = data.get('name')
    if not isinstance(name, str) or not name:
        raise ConfigError(f'{where}: missing or empty key \'name\'')
    description = str(data.get('description', ''))

    adata = require_mapping(data, 'actuator', where)
    reject_unknown(adata, {'config', 'sample'}, f'{where}.actuator')
    apath = _resolve(base, str(adata.get('config', 'actuator.yaml')))
    sample = adata.get('sample')
    if sample is not None:
        sample = require_int(adata, 'sample', f'{where}.actuator', low=1)
    actuator = act.load_actuator_params(apath, sample=sample)

    mdata = require_mapping(data, 'mechanics', where)
    reject_unknown(mdata, {'config'}, f'{where}.mechanics')
    mechanics = load_mechanics(_resolve(base, str(mdata.get('config', 'mechanics.yaml'))))

    rdata = require_mapping(data, 'rotor', where)
    w = f'{where}.rotor'
    geo_keys = ('inner_diameter_m', 'outer_diameter_m', 'thickness_m', 'tooth_height_m',
                'tooth_length_m', 'density_kg_m3')
    dyn_keys = ('viscous_friction_nms', 'coulomb_friction_nm', 'load_torque_nm',
                'initial_angle_deg')
    reject_unknown(rdata, set(geo_keys) | set(dyn_keys) | {'n_teeth'}, w)
    rotor = RotorGeometry(
        **{k: require_float(rdata, k, w, low=0.0, low_inclusive=False) for k in geo_keys},
        n_teeth=require_int(rdata, 'n_teeth', w, low=1, high=64))
    dyn = RotorDynamics(
        viscous_friction_nms=require_float(rdata, 'viscous_friction_nms', w, low=0.0,
                                           high=1.0),
        coulomb_friction_nm=require_float(rdata, 'coulomb_friction_nm', w, low=0.0, high=1.0),
        load_torque_nm=require_float(rdata, 'load_torque_nm', w, low=-1.0, high=1.0),
        initial_angle_rad=math.radians(require_float(rdata, 'initial_angle_deg', w,
                                                     low=-360.0, high=360.0)))

    sdata = require_mapping(data, 'stator', where)
    w = f'{where}.stator'
    reject_unknown(sdata, {'clamp_radius_m', 'actuator_angles_deg', 'tilt_deg', 'polarity'}, w)
    angles = _angles(sdata, 'actuator_angles_deg', w, None)
    n = len(angles)
    pol = sdata.get('polarity')
    if not (isinstance(pol, list) and len(pol) == n and all(p in (-1, 1) for p in pol)):
        raise ConfigError(f'{w}.polarity: expected {n} values of +1 or -1, got {pol!r}')
    stator = StatorGeometry(
        clamp_radius_m=require_float(sdata, 'clamp_radius_m', w, low=0.0, high=1.0,
                                     low_inclusive=False),
        actuator_angles_rad=angles,
        tilt_rad=_angles(sdata, 'tilt_deg', w, n),
        polarity=tuple(int(p) for p in pol))
    if stator.clamp_radius_m <= actuator.geometry.length_m * 0.5:
        raise ConfigError(f'{w}.clamp_radius_m = {stator.clamp_radius_m} is too small for '
                          f'{actuator.geometry.length_m} m strips')

    pdata = require_mapping(data, 'physics', where)
    reject_unknown(pdata, {'time_step_s'}, f'{where}.physics')
    dt = require_float(pdata, 'time_step_s', f'{where}.physics', low=1e-5, high=0.01)

    ddata = require_mapping(data, 'drive', where)
    w = f'{where}.drive'
    reject_unknown(ddata, {'amplitude_v', 'period_s', 'phase_offsets_deg', 'max_voltage_v'}, w)
    drive = DriveDefaults(
        amplitude_v=require_float(ddata, 'amplitude_v', w, low=0.0, high=10.0),
        period_s=require_float(ddata, 'period_s', w, low=0.0, high=3600.0,
                               low_inclusive=False),
        phase_offsets_rad=_angles(ddata, 'phase_offsets_deg', w, n),
        max_voltage_v=require_float(ddata, 'max_voltage_v', w, low=0.0, high=10.0,
                                    low_inclusive=False))
    devs = data.get('deviations', [])
    if not isinstance(devs, list) or not all(isinstance(d, str) for d in devs):
        raise ConfigError(f'{where}.deviations: expected a list of strings')
    return MotorConfig(
        name=name, description=description, actuator=actuator, mechanics=mechanics,
        rotor=rotor, rotor_dynamics=dyn, stator=stator, drive=drive, time_step_s=dt,
        stage_angle_rad=math.pi / rotor.n_teeth,
        deviations=tuple(devs), source=source)


# ---------------------------------------------------------------------------------------
# State
# ---------------------------------------------------------------------------------------


_STATE_SCALARS = ('time_s', 'rotor_angle_rad', 'rotor_speed_radps', 'rotor_torque_nm',
                  'load_torque_nm')
_STATE_ARRAYS = ('input_voltage_v', 'current_a', 'polymer_voltage_v', 'curvature_1pm',
                 'tip_deflection_m', 'tip_velocity_mps', 'contact_force_n')


class MotorState(tuple):
    """A snapshot of the whole motor (SI units; arrays have one entry per actuator).

    Immutable (a tuple underneath); the arrays are views of the snapshot's own (7, N) copy,
    never of the simulator's buffers (read-only when built by the constructor). Built in
    well under a microsecond from the simulator's buffers, which matters at one ``step``
    per simulated millisecond; an array view is made only when its attribute is read.

    Scalars: ``time_s``, ``rotor_angle_rad`` (unwrapped), ``rotor_speed_radps``,
    ``rotor_torque_nm`` (contact torque on the rotor), ``load_torque_nm``. Arrays:
    ``input_voltage_v``, ``current_a``, ``polymer_voltage_v``, ``curvature_1pm``,
    ``tip_deflection_m``, ``tip_velocity_mps``, ``contact_force_n``.
    """

    __slots__ = ()

    def __new__(cls, time_s: float, rotor_angle_rad: float, rotor_speed_radps: float,
                rotor_torque_nm: float, load_torque_nm: float, input_voltage_v: Any,
                current_a: Any, polymer_voltage_v: Any, curvature_1pm: Any,
                tip_deflection_m: Any, tip_velocity_mps: Any,
                contact_force_n: Any) -> 'MotorState':
        """Build a state from its fields (the arrays are copied, read-only)."""
        rows = np.array([input_voltage_v, current_a, polymer_voltage_v, curvature_1pm,
                         tip_deflection_m, tip_velocity_mps, contact_force_n], dtype=np.float64)
        if rows.ndim != 2:
            raise SimulationError('MotorState arrays must all have one entry per actuator')
        rows.flags.writeable = False
        return tuple.__new__(cls, (float(time_s), float(rotor_angle_rad),
                                   float(rotor_speed_radps), float(rotor_torque_nm),
                                   float(load_torque_nm), rows))

    def __getnewargs__(self) -> tuple[Any, ...]:
        """Return the constructor arguments (pickle, copy)."""
        return (*self[:5], *self[5])

    time_s = property(lambda self: self[0], doc='simulated time (s)')
    rotor_angle_rad = property(lambda self: self[1], doc='rotor angle, unwrapped (rad)')
    rotor_speed_radps = property(lambda self: self[2], doc='rotor speed (rad/s)')
    rotor_torque_nm = property(lambda self: self[3], doc='contact torque on the rotor (N m)')
    load_torque_nm = property(lambda self: self[4], doc='external load torque (N m)')
    input_voltage_v = property(lambda self: self[5][0], doc='applied voltage per actuator (V)')
    current_a = property(lambda self: self[5][1], doc='current per actuator (A)')
    polymer_voltage_v = property(lambda self: self[5][2], doc='polymer potential (V)')
    curvature_1pm = property(lambda self: self[5][3], doc='free curvature (1/m)')
    tip_deflection_m = property(lambda self: self[5][4], doc='tip deflection (m)')
    tip_velocity_mps = property(lambda self: self[5][5], doc='tip velocity (m/s)')
    contact_force_n = property(lambda self: self[5][6], doc='tip contact force (N)')

    def as_dict(self) -> dict[str, Any]:
        """Return the fields as a dict (arrays as views of the snapshot's copy)."""
        return {name: getattr(self, name) for name in (*_STATE_SCALARS, *_STATE_ARRAYS)}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MotorState):
            return NotImplemented
        return tuple.__eq__(self[:5], other[:5]) and np.array_equal(self[5], other[5])

    def __ne__(self, other: object) -> bool:
        eq = self.__eq__(other)
        return eq if eq is NotImplemented else not eq

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        fields = ', '.join(f'{n}={v!r}' for n, v in self.as_dict().items())
        return f'MotorState({fields})'


_new_state = tuple.__new__


@dataclass
class EnergyLedger:
    """Energies accumulated since the last reset (J)."""

    electrical_input_j: float
    electrical_stored_j: float
    resistive_loss_j: float
    leakage_loss_j: float
    contact_work_j: float
    rotor_kinetic_j: float
    friction_loss_j: float
    load_work_j: float


# Rotor/global state vector layout (float64)
_S_PHI, _S_OMEGA, _S_TIME, _S_TORQUE = 0, 1, 2, 3
_S_E_IN, _S_E_R, _S_E_Y, _S_W_C, _S_W_F, _S_W_L, _S_EVENTS = 4, 5, 6, 7, 8, 9, 10
_S_SIZE = 11
# Rotor parameter vector layout
_R_J, _R_B, _R_COUL, _R_EPS, _R_LOAD, _R_RHUB, _R_RTIP, _R_HALF, _R_NT, _R_PSI0 = range(10)
_R_L, _R_SLIN, _R_COMP, _R_R = 10, 11, 12, 13
_R_SIZE = 14
# Per-actuator output layout
_O_CURRENT, _O_TIP, _O_TIPVEL, _O_FORCE = 0, 1, 2, 3
_O_SIZE = 4


@njit(cache=True)
def _arc(k: float, length: float) -> tuple[float, float]:
    """Return (x, d) of the tip of an arc of length L and curvature k."""
    th = k * length
    if abs(th) < 1e-4:
        t2 = th * th
        return length * (1.0 - t2 / 6.0), length * th * (0.5 - t2 / 24.0)
    return math.sin(th) / k, (1.0 - math.cos(th)) / k


@njit(cache=True)
def _solve_small(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Gaussian elimination with partial pivoting on the leading n x n block."""
    m = np.empty((n, n + 1))
    for i in range(n):
        for j in range(n):
            m[i, j] = a[i, j]
        m[i, n] = b[i]
    for c in range(n):
        piv = c
        for r in range(c + 1, n):
            if abs(m[r, c]) > abs(m[piv, c]):
                piv = r
        if piv != c:
            for j in range(n + 1):
                tmp = m[c, j]
                m[c, j] = m[piv, j]
                m[piv, j] = tmp
        for r in range(c + 1, n):
            f = m[r, c] / m[c, c]
            for j in range(c, n + 1):
                m[r, j] -= f * m[c, j]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        s = m[i, n]
        for j in range(i + 1, n):
            s -= m[i, j] * x[j]
        x[i] = s / m[i, i]
    return x


@njit(cache=True)
def _lcp(w: np.ndarray, g0: np.ndarray, n: int) -> np.ndarray:
    """Solve lambda >= 0, g0 + W lambda >= 0, complementary; W SPD, n <= 8, by enumeration."""
    lam = np.zeros(n)
    if n == 0:
        return lam
    ok = True
    for i in range(n):
        if g0[i] < 0.0:
            ok = False
    if ok:
        return lam
    best = np.zeros(n)
    for mask in range(1, 1 << n):
        idx = np.empty(n, dtype=np.int64)
        m = 0
        for i in range(n):
            if mask & (1 << i):
                idx[m] = i
                m += 1
        a = np.empty((m, m))
        b = np.empty(m)
        for r in range(m):
            b[r] = -g0[idx[r]]
            for c in range(m):
                a[r, c] = w[idx[r], idx[c]]
        x = _solve_small(a, b, m)
        feasible = True
        for r in range(m):
            if x[r] < 0.0:
                feasible = False
        if not feasible:
            continue
        trial = np.zeros(n)
        for r in range(m):
            trial[idx[r]] = x[r]
        for i in range(n):
            if not (mask & (1 << i)):
                gi = g0[i]
                for j in range(n):
                    gi += w[i, j] * trial[j]
                if gi < -1e-12:
                    feasible = False
                    break
        if feasible:
            return trial
    # not reached for an SPD W; fall back to the unconstrained clip (never silently wrong:
    # the caller's gap check counts it)
    return best


@njit(cache=True)
def _tip_positions(strips: np.ndarray, kappa: np.ndarray, c_tip: np.ndarray, rp: np.ndarray,
                   clamp: np.ndarray, e_dir: np.ndarray, n_dir: np.ndarray,
                   tips: np.ndarray, defl: np.ndarray) -> None:
    """Tip position (motor frame) and lateral deflection of each strip from its state."""
    length = rp[_R_L]
    slin = rp[_R_SLIN]
    for k in range(strips.shape[0]):
        lin = 0.0
        for i in range(strips.shape[1]):
            lin += c_tip[i] * strips[k, i]
        x_arc, d_arc = _arc(kappa[k], length)
        d = lin + d_arc - slin * kappa[k]
        defl[k] = d
        tips[k, 0] = clamp[k, 0] + x_arc * e_dir[k, 0] + d * n_dir[k, 0]
        tips[k, 1] = clamp[k, 1] + x_arc * e_dir[k, 1] + d * n_dir[k, 1]


@njit(cache=True)
def _update_sides(tips: np.ndarray, phi: float, rp: np.ndarray, sides: np.ndarray) -> int:
    """Update which flank side each tip is on, per tooth; return new over-the-top events."""
    nt = int(rp[_R_NT])
    events = 0
    for k in range(tips.shape[0]):
        for j in range(nt):
            psi = phi + rp[_R_PSI0] + 2.0 * math.pi * j / nt
            c = math.cos(psi)
            s = math.sin(psi)
            rho = tips[k, 0] * c + tips[k, 1] * s
            tau = -tips[k, 0] * s + tips[k, 1] * c
            in_radial = rp[_R_RHUB] <= rho <= rp[_R_RTIP]
            if abs(tau) >= rp[_R_HALF]:
                sides[k, j] = 1 if tau > 0.0 else -1
            elif not in_radial:
                sides[k, j] = 0          # above the top face: no side, passing over
            elif sides[k, j] == 0:
                events += 1              # came down into the tooth from above
    return events


@njit(cache=True)
def _motor_step(h: float, u_in: np.ndarray, pa: np.ndarray, rp: np.ndarray,
                v: np.ndarray, y: np.ndarray, strips: np.ndarray, a_aug: np.ndarray,
                ca: np.ndarray, cbk: float, c_tip: np.ndarray, polarity: np.ndarray,
                clamp: np.ndarray, e_dir: np.ndarray, n_dir: np.ndarray, sides: np.ndarray,
                st: np.ndarray, out: np.ndarray, tips: np.ndarray, defl: np.ndarray) -> None:
    """Advance the whole motor one step of length h (see the module docstring)."""
    n_act = v.shape[0]
    n_state = strips.shape[1]
    inv_r = 1.0 / rp[_R_R]
    # electrical: current at the start of the step (for the energy ledger)
    i_start = np.empty(n_act)
    yv_start = np.empty(n_act)
    for k in range(n_act):
        i_start[k] = (u_in[k] - v[k]) * inv_r
        yv_start[k] = act._leakage(v[k], pa) * v[k]
    heun_step(v, y, u_in, h, pa)
    for k in range(n_act):
        i_end = (u_in[k] - v[k]) * inv_r
        out[k, _O_CURRENT] = i_end
        st[_S_E_IN] += 0.5 * h * u_in[k] * (i_start[k] + i_end)
        st[_S_E_R] += 0.5 * h * rp[_R_R] * (i_start[k] ** 2 + i_end ** 2)
        st[_S_E_Y] += 0.5 * h * (yv_start[k] + act._leakage(v[k], pa) * v[k])
    kappa = np.empty(n_act)
    for k in range(n_act):
        kappa[k] = polarity[k] * y[k]
    # strips: free prediction (zero contact force)
    length = rp[_R_L]
    slin = rp[_R_SLIN]
    comp = rp[_R_COMP]
    d_prev = defl.copy()
    free_tip = np.empty((n_act, 2))
    free_d = np.empty(n_act)
    x_arc = np.empty(n_act)
    for k in range(n_act):
        lin = cbk * kappa[k]
        for i in range(n_state):
            lin += ca[i] * strips[k, i]
        xa, da = _arc(kappa[k], length)
        x_arc[k] = xa
        free_d[k] = lin + da - slin * kappa[k]
        free_tip[k, 0] = clamp[k, 0] + xa * e_dir[k, 0] + free_d[k] * n_dir[k, 0]
        free_tip[k, 1] = clamp[k, 1] + xa * e_dir[k, 1] + free_d[k] * n_dir[k, 1]
    # rotor: free prediction (no contact), implicit viscous + regularised Coulomb
    omega = st[_S_OMEGA]
    b_eff = rp[_R_B] + rp[_R_COUL] / max(abs(omega), rp[_R_EPS])
    j_eff = rp[_R_J] + h * b_eff
    load = rp[_R_LOAD]
    omega_free = (rp[_R_J] * omega - h * load) / j_eff
    phi_free = st[_S_PHI] + h * omega_free
    beta = h * h / j_eff
    # contact candidates: the nearest tooth flank per strip
    nt = int(rp[_R_NT])
    cand_k = np.empty(n_act, dtype=np.int64)
    g0 = np.empty(n_act)
    arm = np.empty(n_act)      # side * rho
    lat = np.empty(n_act)      # side * (n . t): lateral share of the flank normal
    m = 0
    for k in range(n_act):
        best_g = 1e300
        best_arm = 0.0
        best_lat = 0.0
        for j in range(nt):
            psi = phi_free + rp[_R_PSI0] + 2.0 * math.pi * j / nt
            c = math.cos(psi)
            s = math.sin(psi)
            rho = free_tip[k, 0] * c + free_tip[k, 1] * s
            tau = -free_tip[k, 0] * s + free_tip[k, 1] * c
            if not (rp[_R_RHUB] <= rho <= rp[_R_RTIP]):
                continue
            side = sides[k, j]
            if abs(tau) >= rp[_R_HALF]:
                side = 1 if tau > 0.0 else -1
            if side == 0:
                continue
            g = side * tau - rp[_R_HALF]
            if g < best_g:
                best_g = g
                best_arm = side * rho
                # t = (-s, c): n . t
                best_lat = side * (-n_dir[k, 0] * s + n_dir[k, 1] * c)
        if best_g < 2e-3:   # within 2 mm: let the complementarity solve decide
            cand_k[m] = k
            g0[m] = best_g
            arm[m] = best_arm
            lat[m] = best_lat
            m += 1
    w = np.empty((m, m))
    for r in range(m):
        for c2 in range(m):
            w[r, c2] = beta * arm[r] * arm[c2]
        w[r, r] += comp * lat[r] * lat[r]
    lam = _lcp(w, g0, m)
    torque = 0.0
    force = np.zeros(n_act)
    for r in range(m):
        torque -= lam[r] * arm[r]
        force[cand_k[r]] = lam[r] * lat[r]
    # commit: rotor
    omega_new = omega_free + h / j_eff * torque
    st[_S_OMEGA] = omega_new
    st[_S_PHI] = st[_S_PHI] + h * omega_new
    st[_S_TORQUE] = torque
    st[_S_W_C] += h * torque * omega_new
    st[_S_W_F] += h * b_eff * omega_new * omega_new
    st[_S_W_L] += h * load * omega_new
    st[_S_TIME] += h
    # commit: strips, [x, kappa, F] @ a_aug
    new = np.empty(n_state)
    for k in range(n_act):
        for i in range(n_state):
            acc = a_aug[n_state, i] * kappa[k] + a_aug[n_state + 1, i] * force[k]
            for q in range(n_state):
                acc += strips[k, q] * a_aug[q, i]
            new[i] = acc
        for i in range(n_state):
            strips[k, i] = new[i]
    _tip_positions(strips, kappa, c_tip, rp, clamp, e_dir, n_dir, tips, defl)
    st[_S_EVENTS] += _update_sides(tips, st[_S_PHI], rp, sides)
    for k in range(n_act):
        out[k, _O_TIP] = defl[k]
        out[k, _O_TIPVEL] = (defl[k] - d_prev[k]) / h
        out[k, _O_FORCE] = abs(force[k]) if m > 0 else 0.0
    # contact force magnitude is lambda (the flank-normal force), not its lateral share
    for r in range(m):
        out[cand_k[r], _O_FORCE] = lam[r]


@njit(cache=True)
def _motor_run(h: float, u_series: np.ndarray, pa: np.ndarray, rp: np.ndarray,
               v: np.ndarray, y: np.ndarray, strips: np.ndarray, a_aug: np.ndarray,
               ca: np.ndarray, cbk: float, c_tip: np.ndarray, polarity: np.ndarray,
               clamp: np.ndarray, e_dir: np.ndarray, n_dir: np.ndarray, sides: np.ndarray,
               st: np.ndarray, out: np.ndarray, tips: np.ndarray, defl: np.ndarray,
               record: bool, rec_rotor: np.ndarray, rec_act: np.ndarray) -> None:
    """Step through ``u_series`` (n_steps, N); optionally record every step."""
    for s in range(u_series.shape[0]):
        _motor_step(h, u_series[s], pa, rp, v, y, strips, a_aug, ca, cbk, c_tip, polarity,
                    clamp, e_dir, n_dir, sides, st, out, tips, defl)
        if record:
            rec_rotor[s, 0] = st[_S_TIME]
            rec_rotor[s, 1] = st[_S_PHI]
            rec_rotor[s, 2] = st[_S_OMEGA]
            rec_rotor[s, 3] = st[_S_TORQUE]
            for k in range(v.shape[0]):
                rec_act[s, k, 0] = u_series[s, k]
                rec_act[s, k, 1] = out[k, _O_CURRENT]
                rec_act[s, k, 2] = v[k]
                rec_act[s, k, 3] = y[k]
                rec_act[s, k, 4] = out[k, _O_TIP]
                rec_act[s, k, 5] = out[k, _O_FORCE]
                rec_act[s, k, 6] = out[k, _O_TIPVEL]


@njit(cache=True)
def _motor_hold(h: float, u: np.ndarray, n_steps: int, pa: np.ndarray, rp: np.ndarray,
                v: np.ndarray, y: np.ndarray, strips: np.ndarray, a_aug: np.ndarray,
                ca: np.ndarray, cbk: float, c_tip: np.ndarray, polarity: np.ndarray,
                clamp: np.ndarray, e_dir: np.ndarray, n_dir: np.ndarray, sides: np.ndarray,
                st: np.ndarray, out: np.ndarray, tips: np.ndarray, defl: np.ndarray,
                snap: np.ndarray) -> bool:
    """Step ``n_steps`` with ``u`` held; fill ``snap``. False (nothing done) if u is not finite.

    ``snap`` rows: input voltage, current, polymer voltage, curvature, tip deflection, tip
    velocity, contact force (what :class:`MotorState` carries per actuator).
    """
    for k in range(u.shape[0]):
        if not math.isfinite(u[k]):
            return False
    for _ in range(n_steps):
        _motor_step(h, u, pa, rp, v, y, strips, a_aug, ca, cbk, c_tip, polarity,
                    clamp, e_dir, n_dir, sides, st, out, tips, defl)
    _fill_snapshot(u, v, y, out, snap)
    return True


@njit(cache=True)
def _fill_snapshot(u: np.ndarray, v: np.ndarray, y: np.ndarray, out: np.ndarray,
                   snap: np.ndarray) -> None:
    for k in range(u.shape[0]):
        snap[0, k] = u[k]
        snap[1, k] = out[k, _O_CURRENT]
        snap[2, k] = v[k]
        snap[3, k] = y[k]
        snap[4, k] = out[k, _O_TIP]
        snap[5, k] = out[k, _O_TIPVEL]
        snap[6, k] = out[k, _O_FORCE]


# ---------------------------------------------------------------------------------------
# Simulator
# ---------------------------------------------------------------------------------------

TRACE_ACTUATOR_FIELDS = ('input_voltage_v', 'current_a', 'polymer_voltage_v', 'curvature_1pm',
                         'tip_deflection_m', 'contact_force_n', 'tip_velocity_mps')


class MotorSimulator:
    """The whole motor, stepped deterministically: ``step(dt_s, phase_voltages_v)``.

    The strip model (FEM assembly, modal reduction) is built once at construction (or read
    from the on-disk cache) and its per-step update matrices are computed once per dt.
    """

    def __init__(self, config: MotorConfig, *, cache_dir: str | None = None,
                 strip_model: StripModel | None = None):
        self.config = config
        self.n_actuators = config.n_actuators
        mech = config.mechanics
        self.strip_model = strip_model or StripModel.from_params(
            config.strip_geometry, mech, **({'cache_dir': cache_dir} if cache_dir else {}))
        self.rotor_mass = rotor_mass_properties(config.rotor)
        self._pa = config.actuator.coefficients()
        self._polarity = np.array(config.stator.polarity, dtype=np.float64)
        n = self.n_actuators
        self._clamp = np.empty((n, 2))
        self._e = np.empty((n, 2))
        self._n = np.empty((n, 2))
        rc = config.stator.clamp_radius_m
        for k, (theta, tilt) in enumerate(zip(config.stator.actuator_angles_rad,
                                              config.stator.tilt_rad)):
            self._clamp[k] = rc * math.cos(theta), rc * math.sin(theta)
            ang = theta + math.pi + tilt
            self._e[k] = math.cos(ang), math.sin(ang)
            self._n[k] = self._e[k, 1], -self._e[k, 0]
        self._systems: dict[float, tuple[Any, ...]] = {}
        self._load_torque = config.rotor_dynamics.load_torque_nm
        self.reset()

    # -- parameters --------------------------------------------------------------------
    @property
    def load_torque_nm(self) -> float:
        """Return the external load torque (N m; positive resists positive rotation)."""
        return self._load_torque

    @load_torque_nm.setter
    def load_torque_nm(self, value: float) -> None:
        x = float(value)
        if not math.isfinite(x):
            raise SimulationError(f'load torque must be finite, got {value!r}')
        self._load_torque = x
        for entry in self._systems.values():
            entry[4][_R_LOAD] = x

    def _system(self, dt: float) -> tuple[Any, ...]:
        entry = self._systems.get(dt)
        if entry is None:
            sysd = self.strip_model.discrete_system(dt)
            a_aug = np.ascontiguousarray(np.vstack([sysd.a.T, sysd.b_curvature, sysd.b_force]))
            ca = np.ascontiguousarray(sysd.c_tip @ sysd.a)
            cbk = float(sysd.c_tip @ sysd.b_curvature)
            c_tip = np.ascontiguousarray(sysd.c_tip)
            rp = self._rotor_params(sysd.tip_compliance_m_per_n)
            entry = (a_aug, ca, cbk, c_tip, rp)
            self._systems[dt] = entry
        rp = entry[4]
        rp[_R_LOAD] = self._load_torque
        return entry

    def _rotor_params(self, compliance: float) -> np.ndarray:
        c = self.config
        rp = np.zeros(_R_SIZE)
        rp[_R_J] = self.rotor_mass.polar_inertia_kg_m2
        rp[_R_B] = c.rotor_dynamics.viscous_friction_nms
        rp[_R_COUL] = c.rotor_dynamics.coulomb_friction_nm
        rp[_R_EPS] = c.rotor_dynamics.coulomb_velocity_epsilon_radps
        rp[_R_LOAD] = self._load_torque
        rp[_R_RHUB] = c.rotor.outer_radius_m
        rp[_R_RTIP] = c.rotor.tooth_tip_radius_m
        rp[_R_HALF] = 0.5 * c.rotor.tooth_length_m
        rp[_R_NT] = c.rotor.n_teeth
        rp[_R_PSI0] = c.rotor_dynamics.initial_angle_rad
        rp[_R_L] = c.actuator.geometry.length_m
        rp[_R_SLIN] = self.strip_model.static_tip_per_curvature_m
        rp[_R_COMP] = compliance
        rp[_R_R] = c.actuator.resistance_ohm
        return rp

    # -- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """Return to the initial state: rest, no charge, rotor at its initial angle."""
        n = self.n_actuators
        self._v = np.zeros(n)
        self._y = np.zeros(n)
        self._strips = self.strip_model.new_state(n)
        self._st = np.zeros(_S_SIZE)
        self._out = np.zeros((n, _O_SIZE))
        self._snap = np.zeros((7, n))
        self._u = self._snap[0]              # the applied voltages (row 0 of the snapshot)
        self._shape = (n,)
        self._kargs: dict[float, tuple[Any, ...]] = {}
        self._tips = np.empty((n, 2))
        self._defl = np.zeros(n)
        self._sides = np.zeros((n, self.config.rotor.n_teeth), dtype=np.int64)
        rp = self._rotor_params(0.0)
        _tip_positions(self._strips, np.zeros(n), np.concatenate(
            [self.strip_model.discrete_system(self.config.time_step_s).c_tip]), rp,
            self._clamp, self._e, self._n, self._tips, self._defl)
        _update_sides(self._tips, 0.0, rp, self._sides)
        _fill_snapshot(self._u, self._v, self._y, self._out, self._snap)

    @property
    def time_s(self) -> float:
        """Return the simulated time (s)."""
        return float(self._st[_S_TIME])

    @property
    def over_tooth_events(self) -> int:
        """Return how often a tip came down into a tooth from above (not in contact)."""
        return int(self._st[_S_EVENTS])

    def _check(self, dt_s: float, u: Any) -> tuple[float, np.ndarray]:
        try:
            dt = float(dt_s)
        except (TypeError, ValueError):
            raise SimulationError(f'dt_s = {dt_s!r} is not a number') from None
        if not (math.isfinite(dt) and 0.0 < dt <= 0.01):
            raise SimulationError(f'dt_s = {dt_s!r} is out of range (0, 0.01] s')
        try:
            arr = np.asarray(u, dtype=np.float64)
        except (TypeError, ValueError):
            raise SimulationError(f'phase voltages {u!r} are not numbers') from None
        if arr.shape != (self.n_actuators,):
            raise SimulationError(
                f'phase voltages have shape {arr.shape}, expected ({self.n_actuators},)')
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f'phase voltages must be finite, got {arr.tolist()}')
        return dt, np.array(arr, dtype=np.float64, order='C')   # own, contiguous, writable

    def step(self, dt_s: float, phase_voltages_v: Any) -> MotorState:
        """Advance one step with the phase voltages held; return the new state."""
        return self._hold(dt_s, 1, phase_voltages_v)

    def advance(self, dt_s: float, n_steps: int, phase_voltages_v: Any) -> MotorState:
        """Advance ``n_steps`` steps of ``dt_s`` with the voltages held (compiled loop)."""
        if type(n_steps) is not int:
            if isinstance(n_steps, bool) or not isinstance(n_steps, np.integer):
                raise SimulationError(f'n_steps = {n_steps!r} must be an integer >= 1')
            n_steps = int(n_steps)
        if n_steps < 1:
            raise SimulationError(f'n_steps = {n_steps!r} must be an integer >= 1')
        return self._hold(dt_s, n_steps, phase_voltages_v)

    def _hold(self, dt_s: float, n_steps: int, u: Any) -> MotorState:
        """Step ``n_steps`` with ``u`` held and return the state.

        The arguments are checked as in :meth:`_check` (a bad call changes nothing), on a
        fast path for a plain float ``dt_s`` seen before and a C-contiguous writable
        float64 array of the right shape (what the kernel is compiled for); anything else
        is checked and copied first.
        """
        args = self._kargs.get(dt_s) if type(dt_s) is float else None
        if (args is None or type(u) is not np.ndarray or u.dtype != _F64
                or u.shape != self._shape
                or not ((f := u.flags).c_contiguous and f.writeable)):
            dt_s, u, args = self._checked(dt_s, u)
        if not _motor_hold(dt_s, u, n_steps, *args):
            raise SimulationError(f'phase voltages must be finite, got {u.tolist()}')
        return self._snapshot()

    def _checked(self, dt_s: float, u: Any) -> tuple[float, np.ndarray, tuple[Any, ...]]:
        dt, arr = self._check(dt_s, u)
        args = self._kargs.get(dt)
        if args is None:
            args = self._kargs[dt] = self._kernel_args(dt)
        return dt, arr, args

    def _kernel_args(self, dt: float) -> tuple[Any, ...]:
        a_aug, ca, cbk, c_tip, rp = self._system(dt)
        return (self._pa, rp, self._v, self._y, self._strips, a_aug, ca, cbk, c_tip,
                self._polarity, self._clamp, self._e, self._n, self._sides, self._st,
                self._out, self._tips, self._defl, self._snap)

    def _snapshot(self) -> MotorState:
        phi, omega, t, torque = self._st[:4].tolist()
        rows = self._snap.copy()
        rows.setflags(write=False)
        return _new_state(MotorState, (t, phi, omega, torque, self._load_torque, rows))

    def run(self, phase_voltage_series_v: np.ndarray, dt_s: float | None = None
            ) -> dict[str, np.ndarray]:
        """Step through a (n_steps, N) voltage series; return every step's values.

        Keys: ``time_s``, ``rotor_angle_rad``, ``rotor_speed_radps``, ``rotor_torque_nm``
        (n_steps,) and the (n_steps, N) arrays of :data:`TRACE_ACTUATOR_FIELDS`.
        """
        dt = self.config.time_step_s if dt_s is None else float(dt_s)
        u = np.ascontiguousarray(phase_voltage_series_v, dtype=np.float64)
        if u.ndim != 2 or u.shape[1] != self.n_actuators:
            raise SimulationError(
                f'voltage series has shape {u.shape}, expected (n_steps, {self.n_actuators})')
        if not np.all(np.isfinite(u)):
            raise SimulationError('voltage series contains NaN or inf')
        self._check(dt, u[0] if len(u) else np.zeros(self.n_actuators))
        a_aug, ca, cbk, c_tip, rp = self._system(dt)
        n = u.shape[0]
        rec_r = np.empty((n, 4))
        rec_a = np.empty((n, self.n_actuators, len(TRACE_ACTUATOR_FIELDS)))
        _motor_run(dt, u, self._pa, rp, self._v, self._y, self._strips, a_aug, ca, cbk, c_tip,
                   self._polarity, self._clamp, self._e, self._n, self._sides, self._st,
                   self._out, self._tips, self._defl, True, rec_r, rec_a)
        if n:
            _fill_snapshot(u[-1].copy(), self._v, self._y, self._out, self._snap)
        trace = {'time_s': rec_r[:, 0], 'rotor_angle_rad': rec_r[:, 1],
                 'rotor_speed_radps': rec_r[:, 2], 'rotor_torque_nm': rec_r[:, 3]}
        for i, name in enumerate(TRACE_ACTUATOR_FIELDS):
            trace[name] = rec_a[:, :, i]
        return trace

    @property
    def state(self) -> MotorState:
        """Return a copy of the current state."""
        return self._snapshot()

    def energy(self) -> EnergyLedger:
        """Return the energy ledger since the last reset."""
        st = self._st
        stored = float(np.sum(act.stored_energy_j(self._v, self.config.actuator)))
        return EnergyLedger(
            electrical_input_j=float(st[_S_E_IN]), electrical_stored_j=stored,
            resistive_loss_j=float(st[_S_E_R]), leakage_loss_j=float(st[_S_E_Y]),
            contact_work_j=float(st[_S_W_C]),
            rotor_kinetic_j=0.5 * self.rotor_mass.polar_inertia_kg_m2 * st[_S_OMEGA] ** 2,
            friction_loss_j=float(st[_S_W_F]), load_work_j=float(st[_S_W_L]))

    # -- geometry for visualisation ----------------------------------------------------
    def tip_positions_m(self) -> np.ndarray:
        """Return the strip tip positions (N, 2) in the motor plane."""
        return self._tips.copy()

    def _strip_points_motor(self, k: int, verts: np.ndarray) -> np.ndarray:
        """Map strip-frame points (x along, y across the width, z lateral) to the motor frame.

        The linear FEM deflection gets the same large-deflection arc correction as the
        contact model's tip (``x -> sin(k x)/k``, lateral ``+ (1 - cos kx)/k - k x^2/2``).
        """
        length = self.config.actuator.geometry.length_m
        kap = self._polarity[k] * self._y[k]
        x = verts[:, 0]
        th = kap * x
        safe = kap if kap != 0.0 else 1.0
        d_arc = np.where(np.abs(th) < 1e-9, 0.5 * kap * x * x, (1.0 - np.cos(th)) / safe)
        x_arc = np.where(np.abs(th) < 1e-9, x, np.sin(th) / safe)
        ratio = self.strip_model.static_tip_per_curvature_m / (0.5 * length * length)
        lat = verts[:, 2] + d_arc - ratio * 0.5 * kap * x * x
        px = self._clamp[k, 0] + x_arc * self._e[k, 0] + lat * self._n[k, 0]
        py = self._clamp[k, 1] + x_arc * self._e[k, 1] + lat * self._n[k, 1]
        return np.column_stack([px, py, verts[:, 1]])   # width centred on the mid-plane

    def strip_centerlines(self, n_points: int = 13) -> np.ndarray:
        """Return the deformed strip mid-lines (N, n_points, 3) in the motor frame (m).

        The mean of the FEM surface's upper and lower (z = +-h) mid-width vertices at
        ``n_points`` stations from clamp to tip: the strip as seen along the rotor axis,
        at a fraction of the cost of the full surface.
        """
        idx = self.__dict__.get('_centerline_idx')
        if idx is None or idx[0] != n_points:
            ref = self.strip_model.surface_vertices(np.zeros(self.strip_model.n_state))
            mid = np.abs(ref[:, 1]) <= 1e-9 + np.min(np.abs(ref[:, 1]))
            h = np.max(np.abs(ref[:, 2]))
            xs = np.unique(np.round(ref[mid, 0], 12))
            stations = xs[np.unique(np.round(np.linspace(0, xs.size - 1, n_points)).astype(int))]
            top, bot = [], []
            for xv in stations:
                at = mid & (np.abs(ref[:, 0] - xv) < 1e-12 + 1e-9 * xv)
                top.append(int(np.flatnonzero(at & (ref[:, 2] > 0.5 * h))[0]))
                bot.append(int(np.flatnonzero(at & (ref[:, 2] < -0.5 * h))[0]))
            idx = (n_points, np.array(top), np.array(bot))
            self._centerline_idx = idx
        _, top, bot = idx
        out = np.empty((self.n_actuators, top.size, 3))
        for k in range(self.n_actuators):
            verts = self.strip_model.surface_vertices(self._strips[k])
            out[k] = self._strip_points_motor(k, 0.5 * (verts[top] + verts[bot]))
        return out

    def strip_triangles(self) -> list[np.ndarray]:
        """Return per actuator the deformed strip surface as (T, 3, 3) triangles (motor frame).

        The FEM surface of the reduced model (linear elasticity) placed on the strip's
        mounting frame, with the arc correction of :meth:`_strip_points_motor`, so the drawn
        tip is where the contact model has it.
        """
        sm = self.strip_model
        faces = np.asarray(sm.surface_faces)
        tri = np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]]) \
            if faces.shape[1] == 4 else faces
        return [self._strip_points_motor(k, sm.surface_vertices(self._strips[k]))[tri]
                for k in range(self.n_actuators)]

    def rotor_triangles(self) -> np.ndarray:
        """Return the rotor (hub and teeth) as (T, 3, 3) triangles in the ROTOR frame."""
        r = self.config.rotor
        n_seg = 24
        z0, z1 = -0.5 * r.thickness_m, 0.5 * r.thickness_m
        tris = []

        def quad(a, b, c, d):
            tris.append((a, b, c))
            tris.append((a, c, d))

        ang = np.linspace(0, 2 * np.pi, n_seg + 1)
        for a0, a1 in zip(ang[:-1], ang[1:]):
            for rad in (r.inner_radius_m, r.outer_radius_m):
                p0 = (rad * math.cos(a0), rad * math.sin(a0))
                p1 = (rad * math.cos(a1), rad * math.sin(a1))
                quad((*p0, z0), (*p1, z0), (*p1, z1), (*p0, z1))
            for z in (z0, z1):
                i0 = (r.inner_radius_m * math.cos(a0), r.inner_radius_m * math.sin(a0), z)
                i1 = (r.inner_radius_m * math.cos(a1), r.inner_radius_m * math.sin(a1), z)
                o0 = (r.outer_radius_m * math.cos(a0), r.outer_radius_m * math.sin(a0), z)
                o1 = (r.outer_radius_m * math.cos(a1), r.outer_radius_m * math.sin(a1), z)
                quad(i0, o0, o1, i1)
        half = 0.5 * r.tooth_length_m
        psi0 = self.config.rotor_dynamics.initial_angle_rad
        for j in range(r.n_teeth):
            psi = psi0 + 2 * math.pi * j / r.n_teeth
            u = np.array([math.cos(psi), math.sin(psi)])
            t = np.array([-math.sin(psi), math.cos(psi)])
            corners = [u * r.outer_radius_m * 0.98 - t * half, u * r.tooth_tip_radius_m - t * half,
                       u * r.tooth_tip_radius_m + t * half, u * r.outer_radius_m * 0.98 + t * half]
            lo = [(*c, z0) for c in corners]
            hi = [(*c, z1) for c in corners]
            quad(*lo)
            quad(*hi)
            for i in range(4):
                quad(lo[i], lo[(i + 1) % 4], hi[(i + 1) % 4], hi[i])
        return np.asarray(tris, dtype=np.float64)


_F64 = np.dtype(np.float64)

_EMPTY2 = np.empty((0, 4))
_EMPTY3 = np.empty((0, 1, len(TRACE_ACTUATOR_FIELDS)))
