"""Fit the actuator's parameters to measured voltage, current and curvature (no ROS).

The paper identified Y1-Y3, the resistances and the curvature lag Tm from measured
currents and curvatures of real strips; :func:`identify` does the same for a user's own
strips. One or more :class:`Measurement` (time, applied voltage, current and, where
measured, curvature or tip deflection) are fitted together by weighted least squares
(``scipy.optimize.least_squares``, bounded, from the start values of Table 1 or a given
actuator YAML), each channel weighted by its own noise level estimated from the data.

What can be fitted, and what cannot be told apart (``STRUCTURAL``, always held):

* ``resistance_ohm``: Ra + Rc. Only the sum enters eqs (1) and (6); the fitted sum is
  split between Ra and Rc as in the start values.
* ``leakage_y1/y2/y3``: the leakage Y(V) of eq (2), seen in the steady current.
* ``anion_concentration_mol_per_m3`` (C-) and ``dielectric_permittivity_f_per_m``
  (kappa_e): the double layer's charge, seen in the current's transient. C1(V) depends on
  them almost only through their product (kappa_e appears alone only in the moment's
  ``-V`` term, a few 1e-4 of it), so the data identify the product and
  :func:`identify` holds kappa_e unless both are freed by name (``HELD_BY_DEFAULT``).
* ``youngs_modulus_pa`` (Ye) and ``mechanical_time_constant_s`` (Tm): the curvature's
  gain and lag (eq 5). The gain is ``alpha0 / Ye`` only, so alpha0 is held.

Free parameters the data cannot identify (a 95 % interval wider than a factor of
``MAX_CI_FACTOR``, a fit onto its bound, or a correlation beyond ``MAX_CORRELATION``
with another: of the pair the one that moves the fit less, ``_effect``) are held at their
start values one at a time and the fit repeated; the result says which and why. A held
parameter's start value is an assumption the other intervals rest on: a start far from
the strip's truth biases them (the report says so).
The confidence intervals come from the Jacobian at the optimum (the covariance
``s^2 (J^T J)^-1`` of the fitted log values), with the weighted residual variance s^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .actuator import ActuatorSimulator
from .actuator_params import CONSTANT_RANGES, ActuatorParams
from .errors import ConfigError, ModelError, excerpt
from .fem import StripGeometry


class DataError(ModelError, ValueError):
    """Measured data that cannot be fitted (missing columns, NaN, time not increasing)."""


#: The parameters :func:`identify` can fit, in the order they are reported.
PARAMETERS = ('resistance_ohm', 'leakage_y1_a_per_v', 'leakage_y2_a_per_v2',
              'leakage_y3_a_per_v3', 'anion_concentration_mol_per_m3',
              'dielectric_permittivity_f_per_m', 'youngs_modulus_pa',
              'mechanical_time_constant_s')
#: Those that need a curvature or tip-deflection channel.
MECHANICAL = ('youngs_modulus_pa', 'mechanical_time_constant_s')
#: Units for the report.
UNITS = {'resistance_ohm': 'ohm', 'leakage_y1_a_per_v': 'A/V', 'leakage_y2_a_per_v2': 'A/V^2',
         'leakage_y3_a_per_v3': 'A/V^3', 'anion_concentration_mol_per_m3': 'mol/m^3',
         'dielectric_permittivity_f_per_m': 'F/m', 'youngs_modulus_pa': 'Pa',
         'mechanical_time_constant_s': 's'}
#: Held always, with the reason.
STRUCTURAL = {
    'electrode_resistance_ohm, diffusion_resistance_ohm':
        'only their sum Ra + Rc enters eqs (1) and (6): the sum is fitted '
        '(resistance_ohm), split as in the start values',
    'coupling_constant_j_per_c':
        'the curvature scales with alpha0 / Ye only: Ye is fitted, alpha0 held',
    'adsorption_charge_c_per_m2, adsorption_constant_m3_per_mol, '
    'proton_concentration_mol_per_m3':
        'the adsorption capacitance Ca is about 0.2 uF against C1\'s 43 mF: no measurable '
        'effect on current or curvature',
    'faraday_c_per_mol, gas_constant_j_per_mol_k, temperature_k':
        'physical constants and the rig\'s temperature, not properties of the strip',
}
#: Held unless freed by name, with the reason: what no current or curvature record
#: separates from another fitted parameter.
HELD_BY_DEFAULT = {
    'dielectric_permittivity_f_per_m':
        'C1(V) depends on kappa_e and C- almost only through their product (kappa_e alone '
        'is a few 1e-4 of the moment): the data identify the product, so kappa_e is held '
        'and C- fitted (free both with --free to see the correlation)',
}
#: A free parameter whose 95 % interval spans more than this factor either way is not
#: identified by the data.
MAX_CI_FACTOR = 2.0
#: Two free parameters correlated beyond this are not told apart by the data.
MAX_CORRELATION = 0.995
#: A free parameter whose 95 % interval is within this fraction of its value either way is
#: pinned by the data; a wider one (up to MAX_CI_FACTOR) is fitted but loosely determined.
PINNED = 0.02
#: A fitted log value may move this far from its start (a factor of e^7 ~ 1100).
LOG_SPAN = 7.0
#: The longest Tm fitted (s).
MAX_TM_S = 100.0
#: The fewest samples a measurement may have.
MIN_SAMPLES = 50
#: The integration step of the fit's simulations, at most (s).
MAX_STEP_S = 1e-3


@dataclass(frozen=True)
class Measurement:
    """One measured run of one strip, SI units; every array the length of ``time_s``.

    ``curvature_1pm`` and ``tip_deflection_m`` are optional (None: not measured; one of
    them is needed to fit Ye and Tm). The strip is taken to be at rest (discharged,
    straight) one sample period before the first sample.
    """

    name: str
    time_s: np.ndarray
    input_voltage_v: np.ndarray
    current_a: np.ndarray
    curvature_1pm: np.ndarray | None = None
    tip_deflection_m: np.ndarray | None = None

    @property
    def mechanical(self) -> str | None:
        """Return the name of the measured mechanical channel, or None."""
        if self.curvature_1pm is not None:
            return 'curvature_1pm'
        return 'tip_deflection_m' if self.tip_deflection_m is not None else None


def measurement(name: str, columns: Mapping[str, Any]) -> Measurement:
    """Return a checked :class:`Measurement` from named columns; DataError naming the problem.

    Needs ``time_s``, ``input_voltage_v`` and ``current_a``; takes ``curvature_1pm`` and
    ``tip_deflection_m`` when present. Refused: a missing column, fewer than
    ``MIN_SAMPLES`` rows, a NaN or infinite value (the first row is named), a time that
    does not increase, a voltage beyond 10 V.
    """
    missing = [c for c in ('time_s', 'input_voltage_v', 'current_a') if c not in columns]
    if missing:
        raise DataError(f'{name}: missing column(s) {missing}; has {excerpt(sorted(columns))}')
    arrays: dict[str, np.ndarray | None] = {}
    for key in ('time_s', 'input_voltage_v', 'current_a', 'curvature_1pm',
                'tip_deflection_m'):
        if key not in columns or columns[key] is None:
            arrays[key] = None
            continue
        try:
            arr = np.asarray(columns[key], dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise DataError(f'{name}: column {key} is not numbers') from None
        arrays[key] = arr
    t, u, cur = arrays['time_s'], arrays['input_voltage_v'], arrays['current_a']
    if t is None or u is None or cur is None:
        raise DataError(f'{name}: time_s, input_voltage_v and current_a must have values')
    n = t.size
    for key, column in arrays.items():
        if column is None:
            continue
        if column.size != n:
            raise DataError(f'{name}: column {key} has {column.size} values, time_s {n}')
        bad = np.flatnonzero(~np.isfinite(column))
        if bad.size:
            raise DataError(f'{name}: {key} is not a finite number in row {bad[0] + 1} '
                            f'({bad.size} such rows)')
    if n < MIN_SAMPLES:
        raise DataError(f'{name}: {n} samples; a fit needs at least {MIN_SAMPLES}')
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0])
        raise DataError(f'{name}: time_s does not increase at row {k + 2} '
                        f'({t[k]:.6g} s, then {t[k + 1]:.6g} s)')
    if np.max(np.abs(u)) > 10.0:
        raise DataError(f'{name}: input_voltage_v reaches {np.max(np.abs(u)):.3g} V, beyond '
                        'the model\'s 10 V')
    return Measurement(name, t, u, cur, arrays['curvature_1pm'], arrays['tip_deflection_m'])


def load_csv(path: str | Path) -> Measurement:
    """Read a CSV in the ``ipmc-motor actuator --csv`` layout (a header row of names)."""
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise DataError(f'{p}: no such file' if not p.exists() else f'{p}: not a regular file')
    try:
        frame = pd.read_csv(p)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError,
            pd.errors.EmptyDataError) as exc:
        raise DataError(f'{p}: not a readable CSV file ({excerpt(str(exc), 120)})') from None
    return measurement(p.name, {str(c).strip(): frame[c].to_numpy() for c in frame.columns})


def synthetic_measurement(params: ActuatorParams, name: str, input_voltage_v: np.ndarray,
                          dt_s: float, seed: int, noise: float = 0.01,
                          mechanical: str | None = 'curvature_1pm',
                          substeps: int = 20) -> Measurement:
    """Return a simulated rig run: ``params``' response plus white noise (tests, studies).

    The strip is solved ``substeps`` times finer than it is sampled (a converged solve,
    not the fit's own discretisation); each channel gets Gaussian noise of ``noise``
    times its peak. ``input_voltage_v[k]`` is held over sample interval k.
    """
    u = np.asarray(input_voltage_v, dtype=float)
    tr = ActuatorSimulator(params, 1).run(np.repeat(u, substeps), dt_s / substeps)
    rng = np.random.default_rng(seed)
    cols: dict[str, Any] = {'time_s': tr['time_s'][substeps - 1::substeps],
                            'input_voltage_v': u}
    for ch in ('current_a', mechanical):
        if ch is not None:
            x = tr[ch][substeps - 1::substeps, 0]
            cols[ch] = x + rng.normal(0.0, noise * float(np.max(np.abs(x))), x.size)
    return measurement(name, cols)


# --------------------------------------------------------------------------- the model
def _with(start: ActuatorParams, values: Mapping[str, float]) -> ActuatorParams:
    """Return ``start`` with the fitted ``values`` (resistance_ohm split as in ``start``)."""
    c = start.constants
    changes = {k: float(v) for k, v in values.items() if k != 'resistance_ohm'}
    if 'resistance_ohm' in values:
        r0 = c.electrode_resistance_ohm + c.diffusion_resistance_ohm
        share = c.electrode_resistance_ohm / r0
        changes['electrode_resistance_ohm'] = float(values['resistance_ohm']) * share
        changes['diffusion_resistance_ohm'] = float(values['resistance_ohm']) * (1 - share)
    return replace(start, constants=replace(c, **changes))


def start_value(params: ActuatorParams, name: str) -> float:
    """Return parameter ``name`` of ``params`` (``resistance_ohm``: Ra + Rc)."""
    if name == 'resistance_ohm':
        return params.resistance_ohm
    return float(getattr(params.constants, name))


def simulate(params: ActuatorParams, data: Measurement,
             max_step_s: float = MAX_STEP_S) -> dict[str, np.ndarray]:
    """Return the model's current, curvature and tip deflection at ``data``'s times.

    The input is held over each sample interval ``(t[k-1], t[k]]`` at ``u[k]`` (the
    ``ipmc-motor actuator`` CSV's own convention, reproduced exactly for uniform samples),
    integrated on a uniform grid of at most ``max_step_s``; outputs are interpolated.
    """
    t = data.time_s
    period = float(np.median(np.diff(t)))
    t0 = t[0] - period                                  # at rest one period before
    sub = max(1, int(math.ceil(period / max_step_s - 1e-9)))
    h = period / sub
    n = int(math.ceil((t[-1] - t0) / h - 1e-6))
    grid = t0 + h * np.arange(1, n + 1)                  # step ends
    idx = np.minimum(np.searchsorted(t, grid - 1e-9 * h, side='left'), t.size - 1)
    u = data.input_voltage_v[idx]
    tr = ActuatorSimulator(params, 1).run(u, h)
    out = {}
    for key in ('current_a', 'curvature_1pm', 'tip_deflection_m'):
        out[key] = np.interp(t, grid, tr[key][:, 0])
    return out


def noise_level(x: np.ndarray) -> float:
    """Return a robust estimate of the white noise on ``x`` (from its second differences).

    Floored at 1e-9 of the channel's RMS (noise-free data); the intervals do not rest on
    it, each channel's variance being re-estimated from its residuals at the optimum.
    """
    d2 = x[2:] - 2.0 * x[1:-1] + x[:-2]
    sigma = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    rms = float(np.sqrt(np.mean(x * x)))
    return max(sigma, 1e-9 * rms, 1e-300)


# --------------------------------------------------------------------------- the fit
@dataclass(frozen=True)
class Estimate:
    """One fitted parameter: value, 95 % interval, start value; ``free`` or why held."""

    name: str
    value: float
    low: float
    high: float
    start: float
    free: bool
    reason: str = ''

    @property
    def half_width(self) -> float:
        """Return the 95 % interval's half width relative to the value (0 when held)."""
        return 0.5 * (self.high - self.low) / self.value if self.value else math.inf

    @property
    def pinned(self) -> bool:
        """Return whether the data pin this free parameter to within ``PINNED``."""
        return self.free and self.half_width <= PINNED


@dataclass
class FitResult:
    """The outcome of :func:`identify`."""

    params: ActuatorParams
    estimates: dict[str, Estimate]
    correlation: np.ndarray          # of the free parameters, in ``free`` order
    free: list[str]
    held: dict[str, str]             # parameter -> why it was held
    rms: dict[str, float]            # channel -> RMS error over all the data
    mse_without_lag: float | None    # the mechanical channel's MSE refitted with Tm = 0
    mse_with_lag: float | None
    evaluations: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def loose(self) -> list[str]:
        """Return the free parameters the data do not pin to ``PINNED`` (fitted, loose)."""
        return [n for n in self.free if not self.estimates[n].pinned]

    def lines(self) -> list[str]:
        """Return the report: each parameter, the holds, correlations, errors."""
        out = ['parameter                              value        95 % interval'
               '                  start']
        for name in PARAMETERS:
            e = self.estimates[name]
            if e.free:
                ci = f'[{e.low:.4g}, {e.high:.4g}]'
            else:
                ci = 'held'
            loose = '' if not e.free or e.pinned else \
                f'  (loosely determined: +-{100 * e.half_width:.2g} %)'
            out.append(f'  {name:<36} {e.value:<12.5g} {ci:<30} {e.start:.4g} '
                       f'{UNITS[name]}{loose}')
        for name, why in self.held.items():
            out.append(f'held {name}: {why}')
        for name in self.loose:
            e = self.estimates[name]
            out.append(f'not identified to {100 * PINNED:g} % by the data: {name} (95 % '
                       f'interval +-{100 * e.half_width:.2g} %): fitted, but more data (other '
                       'voltages, lower noise) would pin it')
        for names, why in STRUCTURAL.items():
            out.append(f'held {names}: {why}')
        if len(self.free) > 1:
            out.append('correlation of the free parameters:')
            for i, a in enumerate(self.free):
                row = ' '.join(f'{self.correlation[i, j]:+.2f}' for j in range(len(self.free)))
                out.append(f'  {a:<36} {row}')
        for ch, v in self.rms.items():
            out.append(f'rms error {ch}: {v:.4g}')
        if self.mse_with_lag is not None and self.mse_without_lag is not None:
            gain = 100.0 * (1.0 - self.mse_with_lag / self.mse_without_lag) \
                if self.mse_without_lag > 0 else 0.0
            tm = self.estimates['mechanical_time_constant_s']
            how = 'fitted' if tm.free else 'held'
            out.append(f'mean-square error of the mechanical channel: {self.mse_with_lag:.4g} '
                       f'with G(s) (Tm {how}, {tm.value:.4g} s), {self.mse_without_lag:.4g} '
                       f'without (Tm = 0, refitted): G(s) lowers it by {gain:.1f} %')
        out.extend(self.notes)
        return out


class _Problem:
    """The weighted residuals of a set of measurements as a function of the free values."""

    def __init__(self, start: ActuatorParams, data: Sequence[Measurement],
                 free: Sequence[str], fixed: Mapping[str, float]) -> None:
        self.start, self.data, self.free, self.fixed = start, list(data), list(free), fixed
        self.sigma = []
        for d in self.data:
            s = {'current_a': noise_level(d.current_a)}
            if d.mechanical:
                s[d.mechanical] = noise_level(getattr(d, d.mechanical))
            self.sigma.append(s)
        self.evaluations = 0

    @staticmethod
    def is_log(name: str) -> bool:
        return name != 'mechanical_time_constant_s'

    def to_x(self, values: Mapping[str, float]) -> np.ndarray:
        return np.array([math.log(max(values[n], 1e-300)) if self.is_log(n) else values[n]
                         for n in self.free])

    def from_x(self, x: np.ndarray) -> dict[str, float]:
        vals = dict(self.fixed)
        for n, xi in zip(self.free, x):
            vals[n] = math.exp(xi) if self.is_log(n) else float(xi)
        return vals

    def params(self, x: np.ndarray) -> ActuatorParams:
        return _with(self.start, self.from_x(x))

    def residuals(self, x: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        p = self.params(x)
        parts = []
        for d, sig in zip(self.data, self.sigma):
            try:
                sim = simulate(p, d)
            except ModelError:
                return np.full(self.size, 1e6)
            for ch, s in sig.items():
                parts.append((sim[ch] - getattr(d, ch)) / s)
        r = np.concatenate(parts)
        return np.where(np.isfinite(r), r, 1e6)

    def blocks(self) -> list[slice]:
        """Return the slice of the residual vector of each channel of each file."""
        out, at = [], 0
        for d, sig in zip(self.data, self.sigma):
            for _ in sig:
                out.append(slice(at, at + d.time_s.size))
                at += d.time_s.size
        return out

    @property
    def size(self) -> int:
        return sum(d.time_s.size * len(s) for d, s in zip(self.data, self.sigma))


def _bounds(problem: _Problem, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the fit's bounds: ``LOG_SPAN`` about the start values (Tm: 0 to MAX_TM_S)."""
    lo = np.array([c - LOG_SPAN if problem.is_log(n) else 0.0
                   for n, c in zip(problem.free, centre)])
    hi = np.array([c + LOG_SPAN if problem.is_log(n) else MAX_TM_S
                   for n, c in zip(problem.free, centre)])
    return lo, hi


def _solve(problem: _Problem, x0: np.ndarray,
           centre: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (x, Jacobian, weighted residuals) of the bounded fit from ``x0``."""
    from scipy.optimize import least_squares

    lo, hi = _bounds(problem, centre)
    x0 = np.clip(x0, lo, hi)
    res = least_squares(problem.residuals, x0, bounds=(lo, hi), method='trf',
                        x_scale='jac', diff_step=1e-4, xtol=1e-10, ftol=1e-10,
                        gtol=1e-10, max_nfev=200 * (len(x0) + 1))
    return res.x, res.jac, res.fun


def _uncertainty(problem: _Problem, jac: np.ndarray,
                 fun: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (standard errors, correlation) of the fitted values from the Jacobian.

    Each channel of each file gets its own residual variance at the optimum (its rows
    of J rescaled by it), so a channel whose noise the first estimate got wrong neither
    narrows nor widens the intervals of the parameters the other channels pin.
    """
    m, n = jac.shape
    dof = m / max(1, m - n)
    w = np.ones(m)
    for block in problem.blocks():
        r = fun[block]
        w[block] = 1.0 / math.sqrt(max(float(np.mean(r * r)) * dof, 1e-300))
    jw = jac * w[:, None]
    cov = np.linalg.pinv(jw.T @ jw)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid='ignore', divide='ignore'):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    return se, corr


def _effect(problem: _Problem, x: np.ndarray, jac: np.ndarray, name: str) -> float:
    """Return how much the weighted residuals move per relative change of ``name``.

    The Jacobian column of its log value (Tm: times its value): of two parameters the data
    cannot tell apart, the one of smaller effect is held (a wrong start value of it biases
    the fit the least).
    """
    k = problem.free.index(name)
    norm = float(np.linalg.norm(jac[:, k]))
    return norm if problem.is_log(name) else norm * abs(float(x[k]))


def _worst(problem: _Problem, x: np.ndarray, se: np.ndarray, corr: np.ndarray,
           centre: np.ndarray, jac: np.ndarray) -> tuple[tuple[str, ...], str] | None:
    """Return (the parameters one of which to hold, why), or None when all are identified.

    Two free parameters the data cannot tell apart come as a pair (the caller holds the
    one of smaller ``_effect``); otherwise, of those with too wide an interval or on a
    bound, the one of smallest effect (the least informed, whose wrong start value biases
    the others least).
    """
    free = problem.free
    lo, hi = _bounds(problem, centre)
    span = hi - lo
    at_bound = [bool(min(x[k] - lo[k], hi[k] - x[k]) < 1e-6 * span[k]) for k in range(len(x))]
    pairs = [(abs(corr[i, j]), i, j) for i in range(len(free)) for j in range(i + 1, len(free))
             if abs(corr[i, j]) > MAX_CORRELATION]
    if pairs:
        c, i, j = max(pairs)
        return (free[i], free[j]), f'{corr[i, j]:+.4f}'
    spans = []
    for k, n in enumerate(free):
        half = 1.96 * se[k]
        if problem.is_log(n):
            factor = math.exp(min(half, 700.0))
        else:                        # (Tm, fitted as itself: its interval against its value)
            factor = (x[k] + half) / x[k] if x[k] > 0 else math.inf
        if factor > MAX_CI_FACTOR or at_bound[k]:
            spans.append((_effect(problem, x, jac, n), math.inf if at_bound[k] else factor, n))
    if spans:                            # the one that moves the fit least
        _, factor, n = min(spans)
        if math.isinf(factor):
            return (n,), ('not identified by the data (the fit ran onto its bound): held at '
                          'its start value')
        return (n,), (f'not identified by the data (its 95 % interval spans a factor of '
                      f'{factor:.3g}): held at its start value')
    return None


def _free_and_held(data: Sequence[Measurement], free: Iterable[str] | None,
                   fixed: Mapping[str, float]) -> tuple[list[str], dict[str, str]]:
    """Return the parameters to fit first and why each other one is held (ConfigError)."""
    free = None if free is None else list(free)
    for n in list(fixed) + list(free or []):
        if n not in PARAMETERS:
            raise ConfigError(f'unknown parameter {excerpt(n)}; fittable: {list(PARAMETERS)}')
    both = [n for n in fixed if n in (free or [])]
    if both:
        raise ConfigError(f'{both[0]} is both free and fixed: say one of them')
    for n, v in fixed.items():
        check_value(n, v)
    held: dict[str, str] = {}
    if free is None:
        candidates = [n for n in PARAMETERS if n not in fixed and n not in HELD_BY_DEFAULT]
        held.update({n: why for n, why in HELD_BY_DEFAULT.items() if n not in fixed})
    else:
        candidates = [n for n in free if n not in fixed]
    if not any(d.mechanical for d in data):
        for n in MECHANICAL:
            if n in candidates:
                candidates.remove(n)
                held[n] = 'no curvature or tip deflection in the data: nothing shows it'
    if free is not None:
        for n in PARAMETERS:
            if n not in candidates and n not in fixed and n not in held:
                held[n] = 'held by request'
    for n, v in fixed.items():
        held[n] = f'fixed by request at {v:g}'
    return candidates, held


def identify(data: Sequence[Measurement], start: ActuatorParams,
             free: Iterable[str] | None = None,
             fixed: Mapping[str, float] | None = None) -> FitResult:
    """Fit ``start``'s parameters to ``data``; return the estimates and the report.

    ``free``: the parameters to fit (default: every one of ``PARAMETERS`` the data can
    identify); ``fixed``: parameters held at given values. A parameter in neither is held
    at its start value. ConfigError for an unknown name, DataError for no data.
    """
    data = list(data)
    if not data:
        raise DataError('no measurements to fit')
    fixed = dict(fixed or {})
    candidates, held = _free_and_held(data, free, fixed)
    starts = {n: start_value(start, n) for n in PARAMETERS}
    values = {**starts, **fixed}
    evaluations = 0

    def fit(free_now: list[str], vals: Mapping[str, float]) -> tuple[Any, ...]:
        nonlocal evaluations
        pr = _Problem(start, data, free_now, {n: vals[n] for n in PARAMETERS
                                              if n not in free_now})
        if not free_now:
            return pr, np.zeros(0), None, None
        xs, jac, fun = _solve(pr, pr.to_x(vals), pr.to_x(starts))
        evaluations += pr.evaluations
        return pr, xs, jac, fun

    problem, x, jac, fun = fit(candidates, values)
    while True:
        if not candidates:
            se, corr = np.zeros(0), np.zeros((0, 0))
            break
        se, corr = _uncertainty(problem, jac, fun)
        worst = _worst(problem, x, se, corr, problem.to_x(starts), jac)
        if worst is None:
            break
        names, why = worst
        values = {**values, **problem.from_x(x)}
        if len(names) == 2:             # of a pair, hold the one that matters less
            e0, e1 = (_effect(problem, x, jac, n) for n in names)
            name, other = (names[0], names[1]) if e0 <= e1 else (names[1], names[0])
            ratio = min(e0, e1) / max(e0, e1, 1e-300)
            held[name] = (f'not told apart from {other} by the data (correlation {why}): '
                          f'held at its start value, {other} fitted ({name} moves the fit '
                          f'{ratio:.2g} x as much as {other}; the intervals of the others '
                          'assume its start value)')
        else:
            name = names[0]
            held[name] = why
        candidates = [n for n in candidates if n != name]
        problem, x, jac, fun = fit(candidates, {**values, name: starts[name]})
        values[name] = starts[name]
    fitted_values = problem.from_x(x)
    params = _with(start, fitted_values)
    estimates = {}
    for n in PARAMETERS:
        v = fitted_values[n]
        if n in candidates:
            k = candidates.index(n)
            half = 1.96 * se[k]
            lo, hi = ((v * math.exp(-half), v * math.exp(half)) if problem.is_log(n)
                      else (max(0.0, v - half), v + half))
            estimates[n] = Estimate(n, v, lo, hi, starts[n], True)
        else:
            estimates[n] = Estimate(n, v, v, v, starts[n], False, held.get(n, ''))
    errors = _errors(params, data)          # (one run per file for both figures)
    rms = _rms(errors)
    mse_with = mse_without = None
    mech = [d for d in data if d.mechanical]
    if mech:                                # G(s) against none, the rest refitted
        mse_with = _mse_mechanical(errors)
        others = [n for n in candidates if n != 'mechanical_time_constant_s']
        nolag = _Problem(start, data, others,
                         {**{n: fitted_values[n] for n in PARAMETERS if n not in others},
                          'mechanical_time_constant_s': 0.0})
        if fitted_values['mechanical_time_constant_s'] == 0.0:
            mse_without = mse_with
        else:
            x2 = np.zeros(0)
            if others:
                x2, _, _ = _solve(nolag, nolag.to_x(fitted_values), nolag.to_x(starts))
                evaluations += nolag.evaluations
            mse_without = _mse_mechanical(_errors(nolag.params(x2), mech))
    return FitResult(params, estimates, corr, list(candidates), held, rms, mse_without,
                     mse_with, evaluations)


def check_value(name: str, value: float) -> None:
    """Raise ConfigError unless ``value`` is a value parameter ``name`` may take."""
    keys = ('electrode_resistance_ohm',) if name == 'resistance_ohm' else (name,)
    low, inclusive = CONSTANT_RANGES[keys[0]]
    ok = math.isfinite(value) and (value >= low if inclusive else value > low)
    if name == 'mechanical_time_constant_s':
        ok = ok and value <= MAX_TM_S
    if not ok:
        bound = f'>= {low:g}' if inclusive else f'> {low:g}'
        top = f' and <= {MAX_TM_S:g}' if name == 'mechanical_time_constant_s' else ''
        raise ConfigError(f'{name} = {value:g}: must be {bound}{top} {UNITS[name]}')


def _errors(params: ActuatorParams, data: Sequence[Measurement]) -> dict[str, np.ndarray]:
    """Return each channel's model-minus-measured errors over ``data`` (one run per file)."""
    errs: dict[str, list[np.ndarray]] = {}
    for d in data:
        sim = simulate(params, d)
        for ch in ('current_a', d.mechanical):
            if ch is not None:
                errs.setdefault(ch, []).append(sim[ch] - getattr(d, ch))
    return {ch: np.concatenate(v) for ch, v in errs.items()}


def _rms(errors: Mapping[str, np.ndarray]) -> dict[str, float]:
    return {ch: float(np.sqrt(np.mean(np.square(e)))) for ch, e in errors.items()}


def _mse_mechanical(errors: Mapping[str, np.ndarray]) -> float:
    mech = [e for ch, e in errors.items() if ch != 'current_a']
    return float(np.mean(np.square(np.concatenate(mech))))


def prediction_error(params: ActuatorParams, data: Measurement) -> dict[str, float]:
    """Return the RMS error of ``params``' prediction of ``data`` per channel (held-out)."""
    return _rms(_errors(params, [data]))


def fitted_mapping(result: FitResult, geometry: StripGeometry) -> dict[str, Any]:
    """Return the actuator YAML mapping of the fitted parameters (the shipped layout)."""
    c = result.params.constants
    constants = {k: float(getattr(c, k)) for k in c.__dataclass_fields__}
    return {'constants': constants,
            'samples': {1: {'length_m': geometry.length_m, 'width_m': geometry.width_m,
                            'thickness_m': geometry.thickness_m}},
            'default_sample': 1}
