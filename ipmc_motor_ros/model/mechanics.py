"""The strips' mechanics settings: ``config/models/mechanics.yaml``, read and validated.

Kept apart from the reduced-order model (:mod:`.reduced`, compiled with numba) so that
reading a motor's configuration does not load the kernels.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .config import (
    config_dir,
    load_yaml,
    reject_unknown,
    require_float,
    require_int,
    require_mapping,
)
from .errors import ConfigError, excerpt
from .fem import StripMaterial, get_resolution
from .limits import POISSON_RATIO_RANGE

#: The strips' time schemes in the motor: backward Euler (L-stable, the default: it
#: annihilates the stiff static-correction vectors after every contact impact) and the
#: implicit midpoint rule (energy-conserving: an undamped strip keeps its energy).
TIME_SCHEMES = ('backward_euler', 'midpoint')


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class MechanicsParams:
    """Contents of ``config/models/mechanics.yaml``."""

    material: StripMaterial
    resolution: str
    n_modes: int
    damping_ratio: float
    cache_dir: str
    time_scheme: str = 'backward_euler'


def load_mechanics(path: str | os.PathLike[str] | None = None,
                   youngs_modulus_pa: float | None = None) -> MechanicsParams:
    """Read and validate the mechanics YAML (default: ``<config>/models/mechanics.yaml``).

    The strip's Young's modulus is the actuator's (Table 1's equivalent modulus ``Ye``, one
    source: ``actuator.yaml``): pass the actuator's, or the default sample's is read.
    """
    p = Path(path) if path is not None else config_dir() / 'models' / 'mechanics.yaml'
    return mechanics_from_mapping(load_yaml(p), p.name, youngs_modulus_pa)


def mechanics_from_mapping(data: Any, where: str = 'mechanics.yaml',
                           youngs_modulus_pa: float | None = None) -> MechanicsParams:
    """Validate a parsed mechanics YAML (see :func:`load_mechanics`)."""
    reject_unknown(data, {'strip', 'model'}, where)
    strip = require_mapping(data, 'strip', where)
    w = f'{where}.strip'
    reject_unknown(strip, {'poisson_ratio', 'density_kg_m3'}, w)
    if youngs_modulus_pa is None:
        from .actuator_params import load_actuator_params
        youngs_modulus_pa = load_actuator_params().constants.youngs_modulus_pa
    material = StripMaterial(
        youngs_modulus_pa=float(youngs_modulus_pa),
        poisson_ratio=require_float(strip, 'poisson_ratio', w, low=POISSON_RATIO_RANGE[0],
                                    high=POISSON_RATIO_RANGE[1]),
        density_kg_m3=require_float(strip, 'density_kg_m3', w, low=0.0, low_inclusive=False))
    model = require_mapping(data, 'model', where)
    w = f'{where}.model'
    reject_unknown(model, {'resolution', 'n_modes', 'damping_ratio', 'cache_dir',
                           'time_scheme'}, w)
    resolution = model.get('resolution')
    if not isinstance(resolution, str):
        raise ConfigError(f'{w}.resolution: expected a resolution name, got {excerpt(resolution)}')
    get_resolution(resolution)
    scheme = model.get('time_scheme', 'backward_euler')
    if scheme not in TIME_SCHEMES:
        raise ConfigError(f'{w}.time_scheme = {excerpt(scheme)}; allowed: {TIME_SCHEMES}')
    cache = model.get('cache_dir')
    if not isinstance(cache, str) or not cache:
        raise ConfigError(f'{w}.cache_dir: expected a directory path, got {excerpt(cache)}')
    return MechanicsParams(
        material=material, resolution=resolution,
        n_modes=require_int(model, 'n_modes', f'{where}.model', low=1, high=64),
        damping_ratio=require_float(model, 'damping_ratio', f'{where}.model', low=0.0,
                                    high=1.0),
        cache_dir=cache, time_scheme=scheme)
