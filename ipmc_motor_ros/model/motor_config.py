"""Motor configuration: the YAML files under ``config/models`` as frozen dataclasses (SI units).

A motor YAML names its actuator sample and strip mechanics files, and gives the rotor, the
stator layout, the strip-tooth contact, the physics step, the paper's drive and the list of
deviations from the paper. :func:`load_motor_config` validates it all and names the key of
any bad value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import actuator_params as act
from .actuator_params import ActuatorParams
from .config import (
    config_dir,
    load_yaml,
    reject_unknown,
    require_float,
    require_int,
    require_mapping,
)
from .errors import ConfigError, excerpt
from .fem import RotorGeometry
from .limits import (
    AMPLITUDE_RANGE_V,
    COMMUTATION_ADVANCE_RANGE_RAD,
    DRIVE_PERIOD_RANGE_S,
    HANDOFF_OVERLAP_RANGE_S,
    LOAD_TORQUE_RANGE_NM,
    N_TEETH_RANGE,
    PHASE_OFFSET_RANGE_RAD,
    SERVO_GAIN_RANGE,
    SPEED_LIMIT_RANGE_RADPS,
    TIME_STEP_RANGE_S,
    VOLTAGE_LIMIT_RANGE_V,
)
from .mechanics import MechanicsParams, load_mechanics, mechanics_from_mapping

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

    viscous_friction_nms: float
    coulomb_friction_nm: float
    load_torque_nm: float
    initial_angle_rad: float
    #: The regularised Coulomb friction's velocity scale (a model constant, not in YAML).
    coulomb_velocity_epsilon_radps: float = 1e-3


@dataclass(frozen=True)
class ContactParams:
    """Strip-tooth contact: Coulomb friction (stick and slip) between strip and tooth."""

    friction_coefficient: float


@dataclass(frozen=True)
class ClosedLoopGains:
    """The encoder commutation's servo, tuned for this motor (model/drive.py ClosedLoopDrive)."""

    kp_v_per_rad: float
    ki_v_per_rad_s: float
    kd_v_per_radps: float
    advance_rad: float
    handoff_overlap_s: float


@dataclass(frozen=True)
class DriveDefaults:
    """This motor's drive: the paper's open loop (eq 7), its limits and the closed loop.

    The one source of the drive's defaults: the CLI, the benchmarks and driver_node (its
    parameter defaults) all take them from here.
    """

    amplitude_v: float
    period_s: float
    min_period_s: float          # shortest period before the motor loses steps
    phase_offsets_rad: tuple[float, ...]
    max_voltage_v: float
    max_speed_radps: float       # fastest speed the closed loop is asked for
    closed_loop: ClosedLoopGains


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
    contact: ContactParams
    drive: DriveDefaults
    time_step_s: float
    stage_angle_rad: float       # pi / n_teeth: the stage of the stepping drive
    deviations: tuple[str, ...] = field(default_factory=tuple)
    source: str = ''

    @property
    def n_actuators(self) -> int:
        """Return the number of actuators."""
        return self.stator.n_actuators

    @property
    def physics_rate_hz(self) -> float:
        """Return the physics step rate, 1 / time_step_s (sim_node's physics_rate default)."""
        return 1.0 / self.time_step_s


def models_dir() -> Path:
    """Return the directory of the shipped model YAML files."""
    return config_dir() / 'models'


def available_configs() -> list[str]:
    """Return the names of the shipped motor configurations."""
    return sorted(p.stem for p in models_dir().glob('*.yaml')
                  if _is_motor_yaml(p))


#: Where the motor YAML keeps what an attribute path of MotorConfig reads, where the two
#: differ (elsewhere the path is the YAML key): the default source ``--help`` names.
_YAML_KEYS = {'rotor_dynamics': 'rotor', 'physics_rate_hz': '1 / physics.time_step_s'}


def yaml_key(attr_path: str) -> str:
    """Return the motor YAML key (or expression) of MotorConfig attribute path ``attr_path``."""
    head, _, rest = attr_path.partition('.')
    key = _YAML_KEYS.get(head, head)
    return f'{key}.{rest}' if rest else key


def _is_motor_yaml(path: Path) -> bool:
    try:
        data = load_yaml(path)
    except ConfigError:
        return False
    return 'stator' in data and 'rotor' in data


def motor_config_path(name_or_path: str | Path) -> Path:
    """Return the YAML file of a shipped motor name (``paper_stepping``) or a path."""
    text = str(name_or_path)
    if text.endswith(('.yaml', '.yml')) or '/' in text or Path(text).is_file():
        return Path(text)
    path = models_dir() / f'{text}.yaml'
    if not path.is_file():
        raise ConfigError(f'unknown motor config {text!r}; shipped: {available_configs()} '
                          '(or give a path to a YAML file)')
    return path


#: The motor an actuator file alone (``ipmc-motor identify``'s output) is mounted in.
DEFAULT_MOTOR = 'paper_stepping'


def load_motor_config(name_or_path: str | Path) -> MotorConfig:
    """Load a shipped configuration by name (``paper_stepping``) or a YAML file by path.

    An actuator file (``constants`` and ``samples``, no ``rotor``: what ``ipmc-motor
    identify`` writes) is taken as ``DEFAULT_MOTOR`` with that actuator and its default
    sample, named ``<DEFAULT_MOTOR>+<file stem>``.
    """
    path = motor_config_path(name_or_path)
    data = load_yaml(path)
    if 'constants' in data and 'samples' in data and 'rotor' not in data:
        base = motor_config_path(DEFAULT_MOTOR)
        motor = dict(load_yaml(base))
        motor['name'] = f'{DEFAULT_MOTOR}+{path.stem}'
        motor['actuator'] = {'config': str(path.resolve())}
        return config_from_mapping(motor, base_dir=base.parent, source=str(path))
    return config_from_mapping(data, base_dir=path.parent, source=str(path))


def _in(data: Mapping[str, Any], key: str, where: str, rng: tuple[float, float],
        low_inclusive: bool = True) -> float:
    return require_float(data, key, where, low=rng[0], high=rng[1],
                         low_inclusive=low_inclusive)


def _drive(ddata: Mapping[str, Any], w: str, n: int) -> DriveDefaults:
    reject_unknown(ddata, {'amplitude_v', 'period_s', 'min_period_s', 'phase_offsets_rad',
                           'max_voltage_v', 'max_speed_radps', 'closed_loop'}, w)
    if 'phase_offsets_rad' not in ddata:
        raise ConfigError(f'{w}: missing key \'phase_offsets_rad\'')
    phases = ddata['phase_offsets_rad']
    if not isinstance(phases, list) or len(phases) != n:
        raise ConfigError(f'{w}.phase_offsets_rad: expected a list of {n} numbers, got '
                          f'{excerpt(phases)}')
    cdata = require_mapping(ddata, 'closed_loop', w)
    wc = f'{w}.closed_loop'
    reject_unknown(cdata, {'kp_v_per_rad', 'ki_v_per_rad_s', 'kd_v_per_radps',
                           'advance_rad', 'handoff_overlap_s'}, wc)
    gains = ClosedLoopGains(
        kp_v_per_rad=_in(cdata, 'kp_v_per_rad', wc, SERVO_GAIN_RANGE),
        ki_v_per_rad_s=_in(cdata, 'ki_v_per_rad_s', wc, SERVO_GAIN_RANGE),
        kd_v_per_radps=_in(cdata, 'kd_v_per_radps', wc, SERVO_GAIN_RANGE),
        advance_rad=_in(cdata, 'advance_rad', wc, COMMUTATION_ADVANCE_RANGE_RAD),
        handoff_overlap_s=_in(cdata, 'handoff_overlap_s', wc, HANDOFF_OVERLAP_RANGE_S))
    drive = DriveDefaults(
        amplitude_v=_in(ddata, 'amplitude_v', w, AMPLITUDE_RANGE_V),
        period_s=_in(ddata, 'period_s', w, DRIVE_PERIOD_RANGE_S),
        min_period_s=_in(ddata, 'min_period_s', w, DRIVE_PERIOD_RANGE_S),
        phase_offsets_rad=tuple(_in({'phase': v}, 'phase', f'{w}.phase_offsets_rad[{i}]',
                                    PHASE_OFFSET_RANGE_RAD) for i, v in enumerate(phases)),
        max_voltage_v=_in(ddata, 'max_voltage_v', w, VOLTAGE_LIMIT_RANGE_V,
                          low_inclusive=False),
        max_speed_radps=_in(ddata, 'max_speed_radps', w, SPEED_LIMIT_RANGE_RADPS),
        closed_loop=gains)
    if drive.amplitude_v > drive.max_voltage_v:
        raise ConfigError(f'{w}: amplitude_v ({drive.amplitude_v} V) must be <= '
                          f'max_voltage_v ({drive.max_voltage_v} V)')
    return drive


#: The longest model ``name`` (it names the model in logs and diagnostics).
MAX_NAME_CHARS = 100
#: The longest model ``description``.
MAX_DESCRIPTION_CHARS = 4000


def _file_name(data: Mapping[str, Any], default: str, where: str) -> str:
    value = data.get('config', default)
    if not isinstance(value, str) or not value or len(value) > 4096:
        raise ConfigError(f'{where}.config: expected a file name, got {excerpt(value)}')
    return value


def _angles(data: Mapping[str, Any], key: str, where: str, n: int | None) -> tuple[float, ...]:
    if key not in data:
        raise ConfigError(f'{where}: missing key {key!r}')
    value = data[key]
    if isinstance(value, (int, float)) and not isinstance(value, bool) and n is not None:
        value = [value] * n
    if not isinstance(value, list) or not value:
        raise ConfigError(f'{where}.{key}: expected a list of numbers, got {excerpt(value)}')
    if n is not None and len(value) != n:
        raise ConfigError(f'{where}.{key}: expected {n} values, got {len(value)}')
    out = []
    for i, v in enumerate(value):
        out.append(math.radians(require_float({key: v}, key, f'{where}[{i}]',
                                              low=-720.0, high=720.0)))
    return tuple(out)


def resolve_reference(base: Path, name: str) -> Path:
    """Find a referenced YAML next to the referring file, else among the shipped models."""
    p = Path(name).expanduser()
    if p.is_absolute():
        return p
    if (base / p).is_file():
        return base / p
    return models_dir() / p


def config_from_mapping(data: Mapping[str, Any], base_dir: Path | None = None,
                        source: str = '',
                        actuator_data: Mapping[str, Any] | None = None,
                        mechanics_data: Mapping[str, Any] | None = None) -> MotorConfig:
    """Build a validated :class:`MotorConfig` from a parsed motor YAML mapping.

    ``actuator_data``, ``mechanics_data``: the parsed actuator and mechanics YAML to use
    instead of the files the motor names (a study varying a Table 1 constant, or run on
    hosts that have not those files at the same paths).
    """
    base = base_dir or models_dir()
    where = Path(source).name or 'motor'
    reject_unknown(data, {'name', 'description', 'actuator', 'mechanics', 'rotor', 'stator',
                          'contact', 'physics', 'drive', 'deviations'}, where)
    name = data.get('name')
    if not isinstance(name, str) or not name:
        raise ConfigError(f'{where}: missing or empty key \'name\'')
    if len(name) > MAX_NAME_CHARS:
        raise ConfigError(f'{where}.name: {excerpt(name)} is longer than {MAX_NAME_CHARS} '
                          'characters')
    description = data.get('description', '')
    if not isinstance(description, str) or len(description) > MAX_DESCRIPTION_CHARS:
        raise ConfigError(f'{where}.description: expected a text of at most '
                          f'{MAX_DESCRIPTION_CHARS} characters, got {excerpt(description)}')

    adata = require_mapping(data, 'actuator', where)
    reject_unknown(adata, {'config', 'sample'}, f'{where}.actuator')
    apath = resolve_reference(base, _file_name(adata, 'actuator.yaml', f'{where}.actuator'))
    sample = adata.get('sample')
    if sample is not None:
        sample = require_int(adata, 'sample', f'{where}.actuator', low=1)
    if actuator_data is None:
        actuator = act.load_actuator_params(apath, sample=sample)
    else:
        actuator = act.params_from_mapping(actuator_data, sample=sample, where=apath.name)

    mdata = require_mapping(data, 'mechanics', where)
    reject_unknown(mdata, {'config'}, f'{where}.mechanics')
    mpath = resolve_reference(base, _file_name(mdata, 'mechanics.yaml', f'{where}.mechanics'))
    if mechanics_data is None:
        mechanics = load_mechanics(mpath, youngs_modulus_pa=actuator.constants.youngs_modulus_pa)
    else:
        mechanics = mechanics_from_mapping(mechanics_data, mpath.name,
                                           actuator.constants.youngs_modulus_pa)

    rdata = require_mapping(data, 'rotor', where)
    w = f'{where}.rotor'
    geo_keys = ('inner_diameter_m', 'outer_diameter_m', 'thickness_m', 'tooth_height_m',
                'tooth_length_m', 'density_kg_m3')
    dyn_keys = ('viscous_friction_nms', 'coulomb_friction_nm', 'load_torque_nm',
                'initial_angle_deg')
    reject_unknown(rdata, set(geo_keys) | set(dyn_keys) | {'n_teeth'}, w)
    rotor = RotorGeometry(
        **{k: require_float(rdata, k, w, low=0.0, low_inclusive=False) for k in geo_keys},
        n_teeth=require_int(rdata, 'n_teeth', w, low=N_TEETH_RANGE[0], high=N_TEETH_RANGE[1]))
    dyn = RotorDynamics(
        viscous_friction_nms=require_float(rdata, 'viscous_friction_nms', w, low=0.0,
                                           high=1.0),
        coulomb_friction_nm=require_float(rdata, 'coulomb_friction_nm', w, low=0.0, high=1.0),
        load_torque_nm=require_float(rdata, 'load_torque_nm', w, low=LOAD_TORQUE_RANGE_NM[0],
                                     high=LOAD_TORQUE_RANGE_NM[1]),
        initial_angle_rad=math.radians(require_float(rdata, 'initial_angle_deg', w,
                                                     low=-360.0, high=360.0)))

    sdata = require_mapping(data, 'stator', where)
    w = f'{where}.stator'
    reject_unknown(sdata, {'clamp_radius_m', 'actuator_angles_deg', 'tilt_deg', 'polarity'}, w)
    angles = _angles(sdata, 'actuator_angles_deg', w, None)
    n = len(angles)
    pol = sdata.get('polarity')
    if not (isinstance(pol, list) and len(pol) == n and all(p in (-1, 1) for p in pol)):
        raise ConfigError(f'{w}.polarity: expected {n} values of +1 or -1, got {excerpt(pol)}')
    stator = StatorGeometry(
        clamp_radius_m=require_float(sdata, 'clamp_radius_m', w, low=0.0, high=1.0,
                                     low_inclusive=False),
        actuator_angles_rad=angles,
        tilt_rad=_angles(sdata, 'tilt_deg', w, n),
        polarity=tuple(int(p) for p in pol))
    if stator.clamp_radius_m <= actuator.geometry.length_m * 0.5:
        raise ConfigError(f'{w}.clamp_radius_m = {stator.clamp_radius_m} is too small for '
                          f'{actuator.geometry.length_m} m strips')

    cdata = require_mapping(data, 'contact', where)
    reject_unknown(cdata, {'friction_coefficient'}, f'{where}.contact')
    contact = ContactParams(friction_coefficient=require_float(
        cdata, 'friction_coefficient', f'{where}.contact', low=0.0, high=2.0))

    pdata = require_mapping(data, 'physics', where)
    reject_unknown(pdata, {'time_step_s'}, f'{where}.physics')
    dt = require_float(pdata, 'time_step_s', f'{where}.physics', low=TIME_STEP_RANGE_S[0],
                       high=TIME_STEP_RANGE_S[1])

    drive = _drive(require_mapping(data, 'drive', where), f'{where}.drive', n)
    devs = data.get('deviations', [])
    if not isinstance(devs, list) or not all(isinstance(d, str) for d in devs):
        raise ConfigError(f'{where}.deviations: expected a list of strings')
    config = MotorConfig(
        name=name, description=description, actuator=actuator, mechanics=mechanics,
        rotor=rotor, rotor_dynamics=dyn, stator=stator, contact=contact, drive=drive,
        time_step_s=dt,
        stage_angle_rad=math.pi / rotor.n_teeth,
        deviations=tuple(devs), source=source)
    if dyn.load_torque_nm == 0.0:    # (within any limit: the blocking torque's steady
        return config                # state needs the compiled kernels, which a driver
    from .scales import load_torque_limit_nm  # reading this file does not load)
    limit = load_torque_limit_nm(config)
    if abs(dyn.load_torque_nm) > limit:
        raise ConfigError(f'{where}.rotor.load_torque_nm = {dyn.load_torque_nm!r} is beyond '
                          f'the {limit:.3g} N m all strips together hold (the blocking '
                          'torque): no load beyond it tests this motor')
    return config


def strip_mounts(stator: StatorGeometry) -> tuple[np.ndarray, np.ndarray]:
    """Return every strip's clamp point (m) and undeformed axis (unit) in the motor frame.

    Strip k is clamped at ``clamp_radius`` on the ray at its actuator angle and points
    inwards, turned by its tilt from radial (rows of two arrays of shape (n, 2)).
    """
    theta = np.asarray(stator.actuator_angles_rad, dtype=float)
    ang = theta + math.pi + np.asarray(stator.tilt_rad, dtype=float)
    clamp = stator.clamp_radius_m * np.column_stack([np.cos(theta), np.sin(theta)])
    return clamp, np.column_stack([np.cos(ang), np.sin(ang)])
