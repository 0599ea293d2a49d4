"""The IPMC actuator: nonlinear electrochemical circuit (eqs 1, 2, 4, 6) and bending (3, 5, 8).

States per actuator: the polymer potential ``V`` (V) and the curvature ``y`` (1/m).

Readings of the paper's typos (``docs/model.md`` gives the reasons; each is pinned by a test):

* Eq (4): ``Gamma(V) = (b/a^2) (x - ln x - 1)`` with ``x = a|V| / (exp(a|V|) - 1)``,
  ``a = F/(R T)``, ``b = F^2 C^- / (kappa_e R T)``. The printed ``ln(aV/(aV - 1))`` is
  read as ``ln x``; this is the first integral of Poisson-Boltzmann, so the field at the
  electrode is ``E_b = sign(V) sqrt(2 Gamma(|V|))`` and ``Gamma ~ b V^2/8`` for small V.
* ``C1(V) = dQ1/dV`` with ``Q1 = W L kappa_e E_b``: the differential capacitance, so that
  charge is conserved. It is ``W L kappa_e sqrt(b)/2`` at V = 0, where the closed form is
  0/0; a series in ``u = a|V|`` is used below ``u = 0.1``.
* ``Ca(V) = W L q1 a s/(1 + s)^2`` with ``s = K1 C_H+ exp(a|V|)`` (Langmuir adsorption
  pseudocapacitance). It is evaluated at ``|V|`` so that the whole model is odd in V, like
  eqs (2)-(4): input -U gives exactly the mirrored response. With Table 1's q1 it is about
  0.2 uF against C1's 43 mF, so this choice changes no result beyond 1e-5.
* Eq (2): ``Y(V) = sign(V) (Y1 |V| + Y2 V^2 + Y3 |V|^3)`` (odd; Y2 in A/V^2, Y3 in A/V^3).
* Eq (1): ``dV/dt = [(U - V)/R - Y(V)] / (C1(V) + Ca(V))`` with ``R = Ra + Rc``; eq (6):
  ``I = (U - V)/R``, the only reading consistent with (1).
* Eq (3): ``M = W alpha0 kappa_e (2h E_b(V) - V)``, h the HALF thickness (90 um).
* Eq (5): ``Tm dy/dt + y = M/(Ye J)`` with ``J = (2/3) W h^3`` (the second moment of area
  of the 2h-thick strip).
* Eq (8): ``y = 2d/(L^2 + d^2)`` (the printed ``d/(L^2 + d)`` is not even dimensionally
  right): the curvature of the circle through the clamp, tangent there, that passes through
  the tip at horizontal distance L and deflection d. Its inverse is
  :func:`deflection_from_curvature_eq8`. The simulator reports the tip deflection of a strip
  of *arc length* L bent to curvature k, ``d = (1 - cos kL)/k``
  (:func:`tip_deflection_from_curvature`); the two differ by ``O((kL)^2)``.

The scalar kernels are compiled with numba: ``@vectorize`` ufuncs (callable with arrays
from Python and with scalars from compiled code) and one Heun (RK2) step shared by the
per-step simulator, the batch runner and the motor. The integrator reads 1/(C1 + Ca) and
M/(Ye J) from fine tables built once per parameter set (see ``TABLE_MAX_V``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit, vectorize

# The parameters live in .actuator_params (no numba there); the names below stay importable
# from here, where callers have always found them.
from .actuator_params import (  # (the kernels' packing layout)
    _P_A,
    _P_C1_SCALE,
    _P_CA_SCALE,
    _P_INV_R,
    _P_INV_YEJ,
    _P_K1C,
    _P_LINEAR_C,
    _P_M_SCALE,
    _P_SIZE,
    _P_SQRT_B,
    _P_TAB_INV_DV,
    _P_TAB_N,
    _P_TM,
    _P_TWO_H,
    _P_Y1,
    _P_Y2,
    _P_Y3,
    ActuatorParams,
)
from .actuator_params import CONSTANT_RANGES as CONSTANT_RANGES
from .actuator_params import TABLE_MAX_V as TABLE_MAX_V
from .actuator_params import TABLE_STEP_V as TABLE_STEP_V
from .actuator_params import ActuatorConstants as ActuatorConstants
from .actuator_params import available_samples as available_samples
from .actuator_params import default_config_path as default_config_path
from .actuator_params import load_actuator_params as load_actuator_params
from .actuator_params import params_from_mapping as params_from_mapping
from .errors import ConfigError, SimulationError
from .kinematics import arc_point, arc_points

_SERIES_U = 0.1  # below this u = a|V| the double-layer functions use their Taylor series

# ---------------------------------------------------------------------------------------
# Compiled scalar kernels
# ---------------------------------------------------------------------------------------


@njit(cache=True)
def _double_layer(u: float) -> tuple[float, float]:
    """Return (G(u), G'(u)) with G = sqrt(2 (x - ln x - 1)), x = u/(e^u - 1), u >= 0.

    ``E_b = sign(V) sqrt(b)/a G(a|V|)`` and ``dE_b/dV = sqrt(b) G'(a|V|)``.
    """
    if u < _SERIES_U:
        u2 = u * u
        g = u * (0.5 + u2 * (-1.0 / 288.0 + u2 * (1.0 / 15360.0 - u2 * 109.0 / 77414400.0)))
        gp = 0.5 + u2 * (-1.0 / 96.0 + u2 * (1.0 / 3072.0 - u2 * 109.0 / 11059200.0))
        return g, gp
    q = math.exp(-u)
    one_q = -math.expm1(-u)                   # 1 - e^-u, accurate for all u > 0
    x = u * q / one_q                         # u/(e^u - 1) without overflow
    ln_x = math.log(u) - u - math.log1p(-q)   # ln x
    f = x - ln_x - 1.0
    dx = q * (one_q - u) / (one_q * one_q)    # dx/du
    df = (1.0 - 1.0 / x) * dx
    g = math.sqrt(2.0 * f)
    return g, df / g


@njit(cache=True)
def leakage_kernel(v: float, p: np.ndarray) -> float:
    """Return the leakage current y1 V + y2 V|V| + y3 V^3 (A) with the packed ``p``."""
    av = abs(v)
    return v * (p[_P_Y1] + av * (p[_P_Y2] + av * p[_P_Y3]))


@njit(cache=True)
def _adsorption_capacitance(v: float, p: np.ndarray) -> float:
    s = p[_P_K1C] * math.exp(min(p[_P_A] * abs(v), 700.0))
    return p[_P_CA_SCALE] * s / ((1.0 + s) * (1.0 + s))


@njit(cache=True)
def _derivatives(v: float, y: float, u_in: float, p: np.ndarray) -> tuple[float, float]:
    """Return (dV/dt, dy/dt) of eqs (1) and (5), reading the tables of ``p``."""
    return derivatives_with(v, y, u_in, p, p[_P_INV_R], 1.0)


@njit(cache=True)
def derivatives_with(v: float, y: float, u_in: float, p: np.ndarray, inv_r: float,
                     gain: float) -> tuple[float, float]:
    """Return (dV/dt, dy/dt) with the series conductance ``inv_r`` and curvature ``gain``.

    ``inv_r`` replaces 1/(Ra + Rc) (0: an open circuit); the static curvature is scaled
    by ``gain`` (1: the strip as identified). Reads the tables of ``p``.
    """
    n = int(p[_P_TAB_N])
    x = abs(v) * p[_P_TAB_INV_DV]
    i = int(x)
    if i >= n - 1:
        return _derivatives_exact_with(v, y, u_in, p, inv_r, gain)
    f = x - i
    j = _P_SIZE + i
    inv_cap = p[j] + f * (p[j + 1] - p[j])
    j += n
    y_static = gain * math.copysign(p[j] + f * (p[j + 1] - p[j]), v)
    dv = ((u_in - v) * inv_r - leakage_kernel(v, p)) * inv_cap
    if p[_P_TM] > 0.0:
        dy = (y_static - y) / p[_P_TM]
    else:
        dy = 0.0
    return dv, dy


@njit(cache=True)
def _derivatives_exact(v: float, y: float, u_in: float, p: np.ndarray) -> tuple[float, float]:
    """Return (dV/dt, dy/dt) of eqs (1) and (5) from the closed forms."""
    return _derivatives_exact_with(v, y, u_in, p, p[_P_INV_R], 1.0)


@njit(cache=True)
def _derivatives_exact_with(v: float, y: float, u_in: float, p: np.ndarray, inv_r: float,
                            gain: float) -> tuple[float, float]:
    """Return (dV/dt, dy/dt) from the closed forms (``inv_r``, ``gain`` as above)."""
    g, gp = _double_layer(p[_P_A] * abs(v))
    if p[_P_LINEAR_C] >= 0.0:
        c1 = p[_P_LINEAR_C]
    else:
        c1 = p[_P_C1_SCALE] * p[_P_SQRT_B] * gp
    cap = c1 + _adsorption_capacitance(v, p)
    dv = ((u_in - v) * inv_r - leakage_kernel(v, p)) / cap
    field_v = math.copysign(p[_P_SQRT_B] / p[_P_A] * g, v)
    y_static = gain * p[_P_M_SCALE] * (p[_P_TWO_H] * field_v - v) * p[_P_INV_YEJ]
    if p[_P_TM] > 0.0:
        dy = (y_static - y) / p[_P_TM]
    else:
        dy = 0.0
    return dv, dy


@njit(cache=True)
def _static_curvature(v: float, p: np.ndarray) -> float:
    g, _ = _double_layer(p[_P_A] * abs(v))
    field_v = math.copysign(p[_P_SQRT_B] / p[_P_A] * g, v)
    return p[_P_M_SCALE] * (p[_P_TWO_H] * field_v - v) * p[_P_INV_YEJ]


@njit(cache=True)
def heun_step(v: np.ndarray, y: np.ndarray, u_in: np.ndarray, h: float,
              p: np.ndarray) -> None:
    """Advance every actuator one Heun (explicit trapezoidal, RK2) step of length h, in place.

    The input is held over the step (zero-order hold). Second order; at h = 1 ms the time
    constants (0.16 s to 1.5 s) keep its error near 2e-7 of the peak, four orders below the
    0.1 % goal, at half the cost of classic RK4. With ``Tm = 0`` the curvature follows its
    static value M/(Ye J) instantly.
    """
    for i in range(v.shape[0]):
        v[i], y[i] = heun_one(v[i], y[i], u_in[i], h, p, p[_P_INV_R], 1.0)


@njit(cache=True)
def heun_one(v0: float, y0: float, ui: float, h: float, p: np.ndarray, inv_r: float,
             gain: float) -> tuple[float, float]:
    """Return one actuator's (V, y) one Heun step on (``derivatives_with``'s arguments)."""
    k1v, k1y = derivatives_with(v0, y0, ui, p, inv_r, gain)
    k2v, k2y = derivatives_with(v0 + h * k1v, y0 + h * k1y, ui, p, inv_r, gain)
    v1 = v0 + 0.5 * h * (k1v + k2v)
    if p[_P_TM] > 0.0:
        return v1, y0 + 0.5 * h * (k1y + k2y)
    return v1, gain * _static_curvature(v1, p)


@njit(cache=True)
def _run(v: np.ndarray, y: np.ndarray, u_series: np.ndarray, h: float, p: np.ndarray,
         v_out: np.ndarray, y_out: np.ndarray) -> None:
    """Step through ``u_series`` (n_steps, N) and record V, y after each step."""
    for k in range(u_series.shape[0]):
        heun_step(v, y, u_series[k], h, p)
        v_out[k] = v
        y_out[k] = y


@njit(cache=True)
def rhs_arrays(v: np.ndarray, y: np.ndarray, u_in: np.ndarray, p: np.ndarray,
               dv: np.ndarray, dy: np.ndarray, exact: bool) -> None:
    """Write the right-hand side (dV/dt, dy/dt) of every actuator into ``dv``, ``dy``."""
    for i in range(v.shape[0]):
        if exact:
            dv[i], dy[i] = _derivatives_exact(v[i], y[i], u_in[i], p)
        else:
            dv[i], dy[i] = _derivatives(v[i], y[i], u_in[i], p)


# Public, vectorised (numpy-broadcasting) forms of the model functions.


@vectorize(['float64(float64, float64, float64)'], cache=True)
def _gamma_u(v: float, a: float, sqrt_b: float) -> float:
    g, _ = _double_layer(a * abs(v))
    return 0.5 * (sqrt_b / a * g) ** 2


@vectorize(['float64(float64, float64, float64)'], cache=True)
def _field_u(v: float, a: float, sqrt_b: float) -> float:
    g, _ = _double_layer(a * abs(v))
    return math.copysign(sqrt_b / a * g, v)


@vectorize(['float64(float64, float64, float64)'], cache=True)
def _dfield_u(v: float, a: float, sqrt_b: float) -> float:
    _, gp = _double_layer(a * abs(v))
    return sqrt_b * gp


def _arr(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def gamma_v2pm2(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return Gamma(|V|) of eq (4), in V^2/m^2."""
    return _gamma_u(_arr(v), params.a_per_v, math.sqrt(params.b_per_m2))


def electrode_field_v_per_m(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return E_b(V) = sign(V) sqrt(2 Gamma(|V|)), the field at the electrode (V/m)."""
    return _field_u(_arr(v), params.a_per_v, math.sqrt(params.b_per_m2))


def double_layer_charge_c(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return Q1(V) = W L kappa_e E_b(V) (C); or C V for a linear capacitance."""
    if params.linear_capacitance_f is not None:
        return params.linear_capacitance_f * _arr(v)
    c = params.constants
    return params.geometry.electrode_area_m2 * c.dielectric_permittivity_f_per_m * (
        electrode_field_v_per_m(v, params))


def double_layer_capacitance_f(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return C1(V) = dQ1/dV (F), finite and smooth at V = 0."""
    if params.linear_capacitance_f is not None:
        return np.full_like(_arr(v), params.linear_capacitance_f)
    c = params.constants
    return params.geometry.electrode_area_m2 * c.dielectric_permittivity_f_per_m * _dfield_u(
        _arr(v), params.a_per_v, math.sqrt(params.b_per_m2))


def adsorption_capacitance_f(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return Ca(V), the adsorption pseudocapacitance (F), evaluated at |V|."""
    p = params._header()
    v = _arr(v)
    s = p[_P_K1C] * np.exp(np.minimum(p[_P_A] * np.abs(v), 700.0))
    return p[_P_CA_SCALE] * s / (1.0 + s) ** 2


def adsorption_charge_c(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return Qa(V) with dQa/dV = Ca(V), Qa(0) = 0 (odd in V)."""
    p = params._header()
    v = _arr(v)
    s = p[_P_K1C] * np.exp(np.minimum(p[_P_A] * np.abs(v), 700.0))
    s0 = p[_P_K1C]
    q = params.geometry.electrode_area_m2 * params.constants.adsorption_charge_c_per_m2 * (
        s / (1.0 + s) - s0 / (1.0 + s0))
    return np.sign(v) * q


def leakage_current_a(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return Y(V) of eq (2), the polymer's nonlinear DC leakage current (A)."""
    c = params.constants
    v = _arr(v)
    av = np.abs(v)
    return v * (c.leakage_y1_a_per_v + av * (c.leakage_y2_a_per_v2
                                             + av * c.leakage_y3_a_per_v3))


def bending_moment_nm(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return M(V) of eq (3), N m."""
    c = params.constants
    g = params.geometry
    return g.width_m * c.coupling_constant_j_per_c * c.dielectric_permittivity_f_per_m * (
        g.thickness_m * electrode_field_v_per_m(v, params) - _arr(v))


def static_curvature_1pm(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return M(V)/(Ye J), the curvature eq (5) settles to at constant V (1/m)."""
    return bending_moment_nm(v, params) / params.bending_stiffness_nm2


def input_current_a(u: Any, v: Any, params: ActuatorParams) -> np.ndarray:
    """Return eq (6): I = (U - V)/R with R = Ra + Rc (A)."""
    return (_arr(u) - _arr(v)) / params.resistance_ohm


def steady_polymer_voltage_v(u: float, params: ActuatorParams) -> float:
    """Solve (U - V)/R = Y(V) for the DC steady state V_ss (Fig 4).

    With V = sign(U) x, x >= 0, eq (2)'s odd Y makes it the cubic
    ``R y3 x^3 + R y2 x^2 + (1 + R y1) x - |U| = 0``, increasing in x (every y >= 0), so
    its one real root in [0, |U|] is V_ss: ``numpy.roots``, then Newton steps to the last
    bit. (Not scipy's brentq: importing scipy.optimize was a third of a second of each
    sim_node start, which needs this for its load-torque range.)
    """
    if u == 0.0:
        return 0.0
    c = params.constants
    r = params.resistance_ohm
    a = abs(float(u))
    coef = (r * c.leakage_y3_a_per_v3, r * c.leakage_y2_a_per_v2,
            1.0 + r * c.leakage_y1_a_per_v, -a)
    roots = np.roots(coef)
    real = roots.real[np.abs(roots.imag) <= 1e-9 * a]
    x = float(np.clip(real[(real >= -1e-12 * a) & (real <= a * (1 + 1e-12))], 0.0, a).max())
    for _ in range(3):
        f = ((coef[0] * x + coef[1]) * x + coef[2]) * x + coef[3]
        df = (3.0 * coef[0] * x + 2.0 * coef[1]) * x + coef[2]
        x = min(max(x - f / df, 0.0), a)
    return math.copysign(x, u)


def stored_energy_j(v: Any, params: ActuatorParams) -> np.ndarray:
    """Return the energy stored in C1 and Ca at potential V: the integral of v dQ (J).

    Integrated by parts, ``E = V Q(V) - int_0^V Q dv``, with the charge integral done by
    Gauss-Legendre quadrature (the integrand is smooth).
    """
    v = np.atleast_1d(_arr(v))
    nodes, weights = np.polynomial.legendre.leggauss(64)
    out = np.empty_like(v)
    for i, vi in enumerate(v):
        t = 0.5 * vi * (nodes + 1.0)
        q = double_layer_charge_c(t, params) + adsorption_charge_c(t, params)
        qv = double_layer_charge_c(vi, params) + adsorption_charge_c(vi, params)
        out[i] = vi * qv - 0.5 * vi * np.dot(weights, q)
    return out


def actuator_rhs(t: float, x: np.ndarray, u: np.ndarray, params: ActuatorParams,
                 exact: bool = True) -> np.ndarray:
    """Return dx/dt for x = [V_1..V_N, y_1..y_N] at input u (N,): python-control style.

    Pure function of its arguments (``t`` is unused: the model is time-invariant). With
    ``exact`` (the default) it evaluates the closed forms; otherwise the tables the
    fixed-step integrator uses.
    """
    x = _arr(x)
    n = x.shape[0] // 2
    u = np.broadcast_to(_arr(u), (n,))
    dv = np.empty(n)
    dy = np.empty(n)
    rhs_arrays(np.ascontiguousarray(x[:n]), np.ascontiguousarray(x[n:]),
              np.ascontiguousarray(u), params.coefficients(), dv, dy, exact)
    return np.concatenate([dv, dy])


# ---------------------------------------------------------------------------------------
# Geometry of the bent strip (eq 8)
# ---------------------------------------------------------------------------------------


def curvature_from_deflection_eq8(d_m: Any, length_m: float) -> np.ndarray:
    """Return eq (8), y = 2d/(L^2 + d^2): curvature from tip deflection at distance L."""
    d = _arr(d_m)
    return 2.0 * d / (length_m ** 2 + d * d)


def deflection_from_curvature_eq8(k_1pm: Any, length_m: float) -> np.ndarray:
    """Invert eq (8): the deflection d at horizontal distance L on a circle of curvature k.

    ``d = (1 - sqrt(1 - (kL)^2))/k`` (the branch through d = 0), valid for |kL| <= 1.
    """
    k = _arr(k_1pm)
    kl2 = (k * length_m) ** 2
    if np.any(kl2 > 1.0):
        raise SimulationError(f'eq (8) has no solution for |k L| > 1 (L = {length_m} m)')
    # (1 - sqrt(1 - s))/k = k L^2 / (1 + sqrt(1 - s)) avoids 0/0 at k = 0
    return k * length_m ** 2 / (1.0 + np.sqrt(1.0 - kl2))


def tip_position_from_curvature(k_1pm: Any, length_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (x, d) of the tip of a strip of arc length L bent to a uniform curvature k.

    ``x = sin(kL)/k`` along the undeformed strip, ``d = (1 - cos kL)/k`` across it.
    """
    k = _arr(k_1pm)
    x, d = arc_points(np.ascontiguousarray(np.atleast_1d(k), dtype=np.float64), float(length_m))
    return x.reshape(k.shape), d.reshape(k.shape)


def tip_deflection_from_curvature(k_1pm: Any, length_m: float) -> np.ndarray:
    """Return d = (1 - cos kL)/k, the tip deflection of an arc of length L (m)."""
    return tip_position_from_curvature(k_1pm, length_m)[1]


# ---------------------------------------------------------------------------------------
# Simulator
# ---------------------------------------------------------------------------------------


@njit(cache=True)
def _step_snapshot(v: np.ndarray, y: np.ndarray, u: np.ndarray, h: float, p: np.ndarray,
                   inv_r: float, length: float, snap: np.ndarray) -> bool:
    """One Heun step with ``u`` held, then ``snap`` rows u, V, I, curvature, deflection.

    False, and nothing done, if ``u`` is not finite. The deflection is the arc's
    (1 - cos kL)/k (:func:`.kinematics.arc_point`).
    """
    for k in range(u.shape[0]):
        if not math.isfinite(u[k]):
            return False
    heun_step(v, y, u, h, p)
    for k in range(u.shape[0]):
        snap[0, k] = u[k]
        snap[1, k] = v[k]
        snap[2, k] = (u[k] - v[k]) * inv_r
        snap[3, k] = y[k]
        snap[4, k] = arc_point(y[k], length)[1]
    return True


@dataclass(frozen=True)
class ActuatorState:
    """A snapshot of N actuators (arrays of length N), SI units."""

    time_s: float
    input_voltage_v: np.ndarray
    polymer_voltage_v: np.ndarray
    current_a: np.ndarray
    curvature_1pm: np.ndarray
    tip_deflection_m: np.ndarray


class ActuatorSimulator:
    """N identical actuators stepped by the fixed-step Heun integrator, deterministic.

    ``step(dt_s, input_voltage_v)`` holds the input over the step; no wall clock is read.
    """

    def __init__(self, params: ActuatorParams, n_actuators: int = 1):
        if n_actuators < 1:
            raise ConfigError(f'n_actuators = {n_actuators} must be >= 1')
        self.params = params
        self.n_actuators = int(n_actuators)
        self._p = params.coefficients()
        self._inv_r = 1.0 / params.resistance_ohm
        self._length = params.geometry.length_m
        self._shape = (self.n_actuators,)
        self._snap = np.zeros((5, self.n_actuators))
        self.reset()

    def reset(self) -> None:
        """Return to rest: V = 0, y = 0, t = 0."""
        self.time_s = 0.0
        self._steps = 0
        self.polymer_voltage_v = np.zeros(self.n_actuators)
        self.curvature_1pm = np.zeros(self.n_actuators)
        self.input_voltage_v = np.zeros(self.n_actuators)

    def _check_input(self, u: Any) -> np.ndarray:
        try:
            arr = np.array(u, dtype=np.float64, order='C')   # own, contiguous, writable
        except (TypeError, ValueError):
            raise SimulationError(f'input voltage {u!r} is not numbers') from None
        if arr.ndim == 0:
            arr = np.full(self.n_actuators, float(arr))
        if arr.shape != (self.n_actuators,):
            raise SimulationError(
                f'input voltage has shape {arr.shape}, expected ({self.n_actuators},)')
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f'input voltage must be finite, got {arr.tolist()}')
        return arr

    def step(self, dt_s: float, input_voltage_v: Any) -> ActuatorState:
        """Advance by ``dt_s`` with the input held; return the state at the end.

        Compiled step and snapshot (current and tip deflection included); the input is
        checked first (a bad call changes nothing), on a fast path for a float64 array.
        """
        if type(dt_s) is not float:
            try:
                dt_s = float(dt_s)
            except (TypeError, ValueError):
                raise SimulationError(f'dt_s = {dt_s!r} is not a number') from None
        if not (dt_s > 0.0 and math.isfinite(dt_s)):
            raise SimulationError(f'dt_s = {dt_s!r} must be a positive finite number')
        u = input_voltage_v
        if (type(u) is not np.ndarray or u.dtype != np.float64 or u.shape != self._shape
                or u.strides != (8,) or not u.flags.writeable):
            u = self._check_input(u)
        if not _step_snapshot(self.polymer_voltage_v, self.curvature_1pm, u, dt_s, self._p,
                              self._inv_r, self._length, self._snap):
            raise SimulationError(f'input voltage must be finite, got {u.tolist()}')
        rows = self._snap.copy()
        self.input_voltage_v = rows[0].copy()
        self._steps += 1
        self.time_s += dt_s
        return ActuatorState(self.time_s, rows[0], rows[1], rows[2], rows[3], rows[4])

    @property
    def state(self) -> ActuatorState:
        """Return a copy of the current state."""
        v = self.polymer_voltage_v.copy()
        k = self.curvature_1pm.copy()
        u = self.input_voltage_v.copy()
        return ActuatorState(
            time_s=self.time_s, input_voltage_v=u, polymer_voltage_v=v,
            current_a=input_current_a(u, v, self.params), curvature_1pm=k,
            tip_deflection_m=tip_deflection_from_curvature(k, self.params.geometry.length_m))

    def run(self, input_series_v: np.ndarray, dt_s: float) -> dict[str, np.ndarray]:
        """Step through a (n_steps, N) input series in compiled code; return the trace.

        The trace holds ``time_s`` (n_steps,) and (n_steps, N) arrays ``input_voltage_v``,
        ``polymer_voltage_v``, ``current_a``, ``curvature_1pm``, ``tip_deflection_m``, each
        sampled at the END of each step (the current uses that step's held input).
        """
        h = float(dt_s)
        if not (h > 0.0 and math.isfinite(h)):
            raise SimulationError(f'dt_s = {dt_s!r} must be a positive finite number')
        u = np.ascontiguousarray(input_series_v, dtype=np.float64)
        if u.ndim == 1:
            u = np.repeat(u[:, None], self.n_actuators, axis=1)
        if u.ndim != 2 or u.shape[1] != self.n_actuators:
            raise SimulationError(
                f'input series has shape {u.shape}, expected (n_steps, {self.n_actuators})')
        if not np.all(np.isfinite(u)):
            raise SimulationError('input series contains NaN or inf')
        n = u.shape[0]
        v_out = np.empty_like(u)
        y_out = np.empty_like(u)
        _run(self.polymer_voltage_v, self.curvature_1pm, u, h, self._p, v_out, y_out)
        if n and not np.all(np.isfinite(v_out[-1])):
            raise SimulationError(
                f'the integration diverged (|V| = {np.nanmax(np.abs(v_out)):.3g} V): the input '
                f'of up to {np.max(np.abs(u)):g} V is beyond what h = {h:g} s resolves')
        t = self.time_s + h * np.arange(1, n + 1)
        self.time_s = float(t[-1]) if n else self.time_s
        self._steps += n
        if n:
            self.input_voltage_v = u[-1].copy()
        return {
            'time_s': t,
            'input_voltage_v': u,
            'polymer_voltage_v': v_out,
            'current_a': input_current_a(u, v_out, self.params),
            'curvature_1pm': y_out,
            'tip_deflection_m': tip_deflection_from_curvature(
                y_out, self.params.geometry.length_m),
        }
