"""The IPMC actuator's parameters: Table 1's constants and Table 2's samples, loaded from YAML.

These dataclasses are kept apart from the compiled kernels (:mod:`.actuator`) so that code
that only reads a motor's configuration (driver_node, the settings, the CLI's checks) does not
load numba: that import is about a second of every such process's start.
:meth:`ActuatorParams.coefficients` packs the kernels' tables and imports them when called.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .config import (
    config_dir,
    load_yaml,
    reject_unknown,
    require_float,
    require_int,
    require_mapping,
)
from .errors import ConfigError, excerpt
from .fem import StripGeometry

# ---------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ActuatorConstants:
    """Paper Table 1, in SI units (the values: ``config/models/actuator.yaml``, their one home)."""

    faraday_c_per_mol: float
    gas_constant_j_per_mol_k: float
    temperature_k: float
    electrode_resistance_ohm: float
    diffusion_resistance_ohm: float
    leakage_y1_a_per_v: float
    leakage_y2_a_per_v2: float
    leakage_y3_a_per_v3: float
    anion_concentration_mol_per_m3: float
    dielectric_permittivity_f_per_m: float
    proton_concentration_mol_per_m3: float
    adsorption_constant_m3_per_mol: float
    coupling_constant_j_per_c: float
    youngs_modulus_pa: float
    adsorption_charge_c_per_m2: float
    mechanical_time_constant_s: float


# (key, low, low_inclusive): what each constant may be. Resistances and everything that
# defines a capacitance must be strictly positive; the leakage and adsorption terms may be
# switched off with 0 (the RC limit); the time constant may be 0 (no lag).
CONSTANT_RANGES: dict[str, tuple[float, bool]] = {
    'faraday_c_per_mol': (0.0, False),
    'gas_constant_j_per_mol_k': (0.0, False),
    'temperature_k': (0.0, False),
    'electrode_resistance_ohm': (0.0, False),
    'diffusion_resistance_ohm': (0.0, False),
    'leakage_y1_a_per_v': (0.0, True),
    'leakage_y2_a_per_v2': (0.0, True),
    'leakage_y3_a_per_v3': (0.0, True),
    'anion_concentration_mol_per_m3': (0.0, False),
    'dielectric_permittivity_f_per_m': (0.0, False),
    'proton_concentration_mol_per_m3': (0.0, True),
    'adsorption_constant_m3_per_mol': (0.0, True),
    'coupling_constant_j_per_c': (0.0, True),
    'youngs_modulus_pa': (0.0, False),
    'adsorption_charge_c_per_m2': (0.0, True),
    'mechanical_time_constant_s': (0.0, True),
}


@dataclass(frozen=True)
class ActuatorParams:
    """Everything one actuator needs: Table 1 constants and a Table 2 sample.

    ``linear_capacitance_f`` replaces C1(V) by a constant (None: the nonlinear
    double-layer capacitance); it exists for the analytic RC limit and for studies.
    """

    constants: ActuatorConstants
    sample_id: int               # Table 2 sample number
    geometry: StripGeometry
    linear_capacitance_f: float | None = None

    # -- derived quantities (SI) -------------------------------------------------------
    @property
    def a_per_v(self) -> float:
        """Return a = F/(R T) (1/V)."""
        c = self.constants
        return c.faraday_c_per_mol / (c.gas_constant_j_per_mol_k * c.temperature_k)

    @property
    def b_per_m2(self) -> float:
        """Return b = F^2 C^- / (kappa_e R T) (1/m^2), the inverse Debye length squared."""
        c = self.constants
        return (c.faraday_c_per_mol ** 2 * c.anion_concentration_mol_per_m3
                / (c.dielectric_permittivity_f_per_m * c.gas_constant_j_per_mol_k
                   * c.temperature_k))

    @property
    def resistance_ohm(self) -> float:
        """Return R = Ra + Rc, the series resistance of eqs (1) and (6)."""
        c = self.constants
        return c.electrode_resistance_ohm + c.diffusion_resistance_ohm

    @property
    def second_moment_m4(self) -> float:
        """Return J = (2/3) W h^3, the second moment of area of the strip."""
        return self.geometry.second_moment_m4

    @property
    def bending_stiffness_nm2(self) -> float:
        """Return Ye J (N m^2)."""
        return self.constants.youngs_modulus_pa * self.second_moment_m4

    @property
    def capacitance_at_zero_f(self) -> float:
        """Return C1(0) = W L kappa_e sqrt(b)/2 (the double layer's linear capacitance)."""
        if self.linear_capacitance_f is not None:
            return self.linear_capacitance_f
        c = self.constants
        return self.geometry.electrode_area_m2 * c.dielectric_permittivity_f_per_m * math.sqrt(
            self.b_per_m2) / 2.0

    def with_sample(self, sample_id: int, geometry: StripGeometry) -> 'ActuatorParams':
        """Return a copy for another sample (only W, L, h change)."""
        return replace(self, sample_id=sample_id, geometry=geometry)

    def coefficients(self) -> np.ndarray:
        """Return the packed parameters of the compiled kernels: a header, then the tables.

        Layout: the ``_P_*`` header, then 1/(C1 + Ca) and M/(Ye J) on the grid
        ``|V| = 0, TABLE_STEP_V, ...``. Computed once per parameter set and cached.
        """
        cached = self.__dict__.get('_coefficients')
        if cached is None:
            from .actuator import (  # (the compiled kernels, loaded on first use)
                adsorption_capacitance_f,
                double_layer_capacitance_f,
                static_curvature_1pm,
            )
            head = self._header()
            n = int(round(TABLE_MAX_V / TABLE_STEP_V)) + 1
            head[_P_TAB_N] = n
            head[_P_TAB_INV_DV] = 1.0 / TABLE_STEP_V
            grid = np.linspace(0.0, TABLE_MAX_V, n)
            inv_cap = 1.0 / (double_layer_capacitance_f(grid, self)
                             + adsorption_capacitance_f(grid, self))
            cached = np.concatenate([head, inv_cap, static_curvature_1pm(grid, self)])
            cached.flags.writeable = False
            object.__setattr__(self, '_coefficients', cached)
        return cached

    def _header(self) -> np.ndarray:
        c = self.constants
        g = self.geometry
        p = np.zeros(_P_SIZE)
        p[_P_A] = self.a_per_v
        p[_P_SQRT_B] = math.sqrt(self.b_per_m2)
        p[_P_C1_SCALE] = g.electrode_area_m2 * c.dielectric_permittivity_f_per_m
        p[_P_CA_SCALE] = g.electrode_area_m2 * c.adsorption_charge_c_per_m2 * self.a_per_v
        p[_P_K1C] = c.adsorption_constant_m3_per_mol * c.proton_concentration_mol_per_m3
        p[_P_Y1] = c.leakage_y1_a_per_v
        p[_P_Y2] = c.leakage_y2_a_per_v2
        p[_P_Y3] = c.leakage_y3_a_per_v3
        p[_P_INV_R] = 1.0 / self.resistance_ohm
        p[_P_M_SCALE] = g.width_m * c.coupling_constant_j_per_c * (
            c.dielectric_permittivity_f_per_m)
        p[_P_TWO_H] = g.thickness_m
        p[_P_INV_YEJ] = 1.0 / self.bending_stiffness_nm2
        p[_P_TM] = c.mechanical_time_constant_s
        p[_P_LINEAR_C] = -1.0 if self.linear_capacitance_f is None else (
            self.linear_capacitance_f)
        return p


_P_A, _P_SQRT_B, _P_C1_SCALE, _P_CA_SCALE, _P_K1C, _P_Y1, _P_Y2, _P_Y3 = range(8)
_P_INV_R, _P_M_SCALE, _P_TWO_H, _P_INV_YEJ, _P_TM, _P_LINEAR_C = range(8, 14)
_P_TAB_N, _P_TAB_INV_DV = 14, 15
_P_SIZE = 16
#: The compiled integrator reads 1/(C1 + Ca) and M/(Ye J) from tables over |V| <= this
#: (linear interpolation, 0.1 mV spacing; beyond it, the closed forms). The tables keep
#: the right-hand side within 2e-7 of the closed forms (test_actuator_model) and make one
#: evaluation about 3x cheaper than the exp/log/sqrt chain.
TABLE_MAX_V = 5.0
TABLE_STEP_V = 1e-4


def default_config_path() -> Path:
    """Return the path of the shipped actuator YAML (``config/models/actuator.yaml``)."""
    return config_dir() / 'models' / 'actuator.yaml'


def params_from_mapping(data: Mapping[str, Any], sample: int | None = None,
                        where: str = 'actuator') -> ActuatorParams:
    """Build validated :class:`ActuatorParams` from a parsed YAML mapping.

    A missing key, a wrong type, NaN/inf, a non-positive resistance or capacitance
    constant, or an unknown sample raises :class:`ConfigError` naming key, value and range.
    """
    reject_unknown(data, {'constants', 'samples', 'default_sample'}, where)
    cdata = require_mapping(data, 'constants', where)
    reject_unknown(cdata, set(CONSTANT_RANGES), f'{where}.constants')
    values = {
        key: require_float(cdata, key, f'{where}.constants', low=low, low_inclusive=incl)
        for key, (low, incl) in CONSTANT_RANGES.items()
    }
    constants = ActuatorConstants(**values)
    samples = require_mapping(data, 'samples', where)
    if sample is None:
        sample = require_int(data, 'default_sample', where, low=1)
    if sample not in samples:
        raise ConfigError(f'{where}: unknown sample {excerpt(sample)}; allowed: '
                          f'{excerpt(sorted(samples, key=repr))}')   # (keys of any type)
    sdata = require_mapping(samples, sample, f'{where}.samples')
    swhere = f'{where}.samples.{sample}'
    reject_unknown(sdata, {'length_m', 'width_m', 'thickness_m'}, swhere)
    geometry = StripGeometry(
        length_m=require_float(sdata, 'length_m', swhere, low=0.0, high=1.0,
                               low_inclusive=False),
        width_m=require_float(sdata, 'width_m', swhere, low=0.0, high=1.0,
                              low_inclusive=False),
        thickness_m=require_float(sdata, 'thickness_m', swhere, low=0.0, high=0.01,
                                  low_inclusive=False),
    )
    return ActuatorParams(constants=constants, sample_id=int(sample), geometry=geometry)


def load_actuator_params(path: str | Path | None = None,
                         sample: int | None = None) -> ActuatorParams:
    """Load :class:`ActuatorParams` from YAML (default: the shipped actuator.yaml)."""
    p = Path(path) if path is not None else default_config_path()
    return params_from_mapping(load_yaml(p), sample=sample, where=p.name)


def available_samples(path: str | Path | None = None) -> list[int]:
    """Return the sample numbers defined in the actuator YAML."""
    p = Path(path) if path is not None else default_config_path()
    return sorted(k for k in require_mapping(load_yaml(p), 'samples', p.name)
                  if isinstance(k, int) and not isinstance(k, bool))
