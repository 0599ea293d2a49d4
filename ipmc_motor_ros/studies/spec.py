"""A study spec: a base motor, the parameters to vary, and how (YAML, validated).

::

    name: tilt_window
    model_config: paper_stepping      # shipped name or motor YAML path
    duration_s: 25.0                  # simulated time of every point (or duration_periods:
    #                                   this many drive periods of each point)
    start: clear                      # from the nearest rotor angle clear of the strips
    seed: 1                           # of the random draws (each point its own stream)
    samples: 1                        # random draws per grid point (with `random:`)
    grid:                             # the Cartesian product of these
      stator.tilt_deg: {start: 4.0, stop: 6.5, count: 6}
      drive.period_s: {values: [11.0, 12.5, 15.0]}
    random:                           # drawn per point
      actuator.constants.youngs_modulus_pa: {scatter: {relative_std: 0.01}}  # about its own
      rotor.viscous_friction_nms: {uniform: {low: 5.0e-7, high: 2.0e-6}}
      drive.amplitude_v: {normal: {mean: 1.0, std: 0.02}}

A parameter is named by its path in the motor YAML (``stator.tilt_deg``,
``rotor.load_torque_nm``, ``drive.amplitude_v``, ``contact.friction_coefficient``,
``actuator.sample``, ...) or, for a constant of the paper's Table 1, by
``actuator.constants.<name>`` in the actuator YAML. A path that names a list in the YAML
(``stator.tilt_deg`` has one value per strip) sets every entry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..model.config import config_dir, load_yaml, reject_unknown, require_float, require_int
from ..model.errors import ConfigError, excerpt

ACTUATOR_CONSTANTS = 'actuator.constants.'
DISTRIBUTIONS = ('normal', 'uniform', 'scatter')
#: Where a point starts: the motor's own initial angle, or the nearest one clear of the
#: strips (a tilt or a tooth size may move the rotor into the resting strips).
STARTS = ('as_configured', 'clear')


class StudyError(ConfigError):
    """A study spec that cannot run (its file, a parameter path, a range, a value)."""


@dataclass(frozen=True)
class Axis:
    """A grid parameter: its path and the values it takes."""

    path: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Draw:
    """A random parameter: its path and distribution.

    ``normal``: a = mean, b = standard deviation; ``uniform``: a = low, b = high;
    ``scatter``: normal about the base motor's own value, a = relative standard deviation.
    """

    path: str
    distribution: str
    a: float
    b: float


@dataclass(frozen=True)
class StudySpec:
    """A validated study spec (see the module docstring for the YAML)."""

    name: str
    model_config: str
    duration_s: float            # simulated time of a point (0: duration_periods decides)
    seed: int
    samples: int
    grid: tuple[Axis, ...]
    random: tuple[Draw, ...]
    start: str = STARTS[0]
    duration_periods: float = 0.0   # or: this many drive periods of the point
    source: str = ''

    def duration_of(self, period_s: float) -> float:
        """Return the simulated time of a point whose drive period is ``period_s``."""
        return self.duration_s if self.duration_s > 0 else self.duration_periods * period_s

    @property
    def parameters(self) -> tuple[str, ...]:
        """Return every varied path, grid first."""
        return tuple(a.path for a in self.grid) + tuple(d.path for d in self.random)


@dataclass(frozen=True)
class Point:
    """One motor run of a study: its index in the expansion and its parameter values."""

    index: int
    values: tuple[tuple[str, Any], ...]

    def as_dict(self) -> dict[str, Any]:
        """Return ``{path: value}``."""
        return dict(self.values)


def _number(value: Any, where: str) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value):
        raise StudyError(f'{where}: expected a finite number, got {excerpt(value)}')
    return value


def _axis(path: str, body: Any, where: str) -> Axis:
    if not isinstance(body, Mapping) or len(body) != 1:
        raise StudyError(f'{where}: give exactly one of values: [...] or start/stop/count')
    if 'values' in body:
        vals = body['values']
        if not isinstance(vals, list) or not vals:
            raise StudyError(f'{where}.values: an empty range (give at least one value)')
        return Axis(path, tuple(_number(v, f'{where}.values') for v in vals))
    raise StudyError(f'{where}: unknown form {sorted(body)}; give values: [...] or '
                     '{start, stop, count}')


def _linspace(path: str, body: Mapping[str, Any], where: str) -> Axis:
    reject_unknown(body, {'start', 'stop', 'count'}, where)
    start = require_float(body, 'start', where)
    stop = require_float(body, 'stop', where)
    count = require_int(body, 'count', where, low=1)
    if count > 1 and start == stop:
        raise StudyError(f'{where}: an empty range (start = stop = {start} with count '
                         f'{count})')
    return Axis(path, tuple(float(x) for x in np.linspace(start, stop, count)))


def _draw(path: str, body: Any, where: str) -> Draw:
    if not isinstance(body, Mapping) or len(body) != 1 or next(iter(body)) not in DISTRIBUTIONS:
        raise StudyError(f'{where}: give one distribution, one of {list(DISTRIBUTIONS)}')
    kind, args = next(iter(body.items()))
    w = f'{where}.{kind}'
    if not isinstance(args, Mapping):
        raise StudyError(f'{w}: expected a mapping')
    if kind == 'scatter':
        reject_unknown(args, {'relative_std'}, w)
        return Draw(path, kind, require_float(args, 'relative_std', w, low=0.0, high=1.0), 0.0)
    if kind == 'normal':
        reject_unknown(args, {'mean', 'std'}, w)
        mean, std = require_float(args, 'mean', w), require_float(args, 'std', w, low=0.0)
        return Draw(path, kind, mean, std)
    reject_unknown(args, {'low', 'high'}, w)
    low, high = require_float(args, 'low', w), require_float(args, 'high', w)
    if not low < high:
        raise StudyError(f'{w}: an empty range (low {low} must be below high {high})')
    return Draw(path, kind, low, high)


def spec_from_mapping(data: Mapping[str, Any], source: str = '') -> StudySpec:
    """Build a :class:`StudySpec` from a parsed YAML mapping (StudyError naming problems)."""
    where = Path(source).name or 'study'
    if not isinstance(data, Mapping):
        raise StudyError(f'{where}: expected a mapping')
    try:
        reject_unknown(data, {'name', 'model_config', 'duration_s', 'duration_periods', 'seed',
                              'samples', 'grid', 'random', 'start', 'description'}, where)
        start = data.get('start', STARTS[0])
        if start not in STARTS:
            raise StudyError(f'{where}.start: {excerpt(start)} is not one of {list(STARTS)}')
        name = data.get('name')
        if not isinstance(name, str) or not name:
            raise StudyError(f'{where}: missing or empty key \'name\'')
        model = data.get('model_config', 'paper_stepping')
        if not isinstance(model, str) or not model:
            raise StudyError(f'{where}.model_config: expected a motor name or YAML path')
        if ('duration_s' in data) == ('duration_periods' in data):
            raise StudyError(f'{where}: give one of duration_s (simulated seconds) or '
                             'duration_periods (drive periods of each point)')
        duration = periods = 0.0
        if 'duration_s' in data:
            duration = require_float(data, 'duration_s', where, low=0.0, high=3600.0,
                                     low_inclusive=False)
        else:
            periods = require_float(data, 'duration_periods', where, low=0.0, high=1000.0,
                                    low_inclusive=False)
        seed = require_int(data, 'seed', where, low=0) if 'seed' in data else 0
        samples = require_int(data, 'samples', where, low=1) if 'samples' in data else 1
        grid, random = [], []
        gdata = data.get('grid', {}) or {}
        rdata = data.get('random', {}) or {}
        for key, kind in (('grid', gdata), ('random', rdata)):
            if not isinstance(kind, Mapping):
                raise StudyError(f'{where}.{key}: expected a mapping of parameter paths')
        for path, body in gdata.items():
            w = f'{where}.grid.{path}'
            if isinstance(body, Mapping) and 'values' not in body:
                grid.append(_linspace(str(path), body, w))
            else:
                grid.append(_axis(str(path), body, w))
        for path, body in rdata.items():
            random.append(_draw(str(path), body, f'{where}.random.{path}'))
    except StudyError:
        raise
    except ConfigError as exc:
        raise StudyError(str(exc)) from None
    paths = [a.path for a in grid] + [d.path for d in random]
    if not paths:
        raise StudyError(f'{where}: no parameter to vary (give grid: or random:)')
    dup = sorted({p for p in paths if paths.count(p) > 1})
    if dup:
        raise StudyError(f'{where}: {dup} varied twice')
    if samples > 1 and not random:
        raise StudyError(f'{where}.samples: {samples} draws of nothing (no random: section)')
    return StudySpec(name=name, model_config=model, duration_s=duration, seed=seed,
                     samples=samples, grid=tuple(grid), random=tuple(random), start=start,
                     duration_periods=periods, source=source)


def spec_path(name_or_path: str | Path) -> Path:
    """Return the file of a shipped study name (``quick_tilt``) or a path."""
    text = str(name_or_path)
    if text.endswith(('.yaml', '.yml')) or '/' in text or Path(text).is_file():
        return Path(text)
    shipped = config_dir() / 'sweeps'
    path = shipped / f'{text}.yaml'
    if not path.is_file():
        names = sorted(p.stem for p in shipped.glob('*.yaml'))
        raise StudyError(f'unknown study {excerpt(text)}; shipped: {names} (or give a spec file)')
    return path


def load_spec(path: str | Path) -> StudySpec:
    """Read and validate a study spec (a file, or the name of a shipped one)."""
    path = spec_path(path)
    try:
        data = load_yaml(path)
    except ConfigError as exc:
        raise StudyError(str(exc)) from None
    return spec_from_mapping(data, source=str(path))


def expand(spec: StudySpec, base: Mapping[str, float] | None = None) -> list[Point]:
    """Return every point of ``spec``, in a fixed order (grid product x samples).

    The random values of point ``i`` come from its own generator, seeded with
    ``(spec.seed, i)``: the same whatever runs the points, in whatever order. ``base``
    holds the base motor's value of each ``scatter`` parameter.
    """
    combos: list[tuple[Any, ...]] = [()]
    for a in spec.grid:
        combos = [c + (v,) for c in combos for v in a.values]
    points = []
    index = 0
    for combo in combos:
        for _ in range(spec.samples):
            values = [(a.path, v) for a, v in zip(spec.grid, combo, strict=True)]
            rng = np.random.default_rng([spec.seed, index])
            for d in spec.random:
                if d.distribution == 'normal':
                    x = rng.normal(d.a, d.b)
                elif d.distribution == 'uniform':
                    x = rng.uniform(d.a, d.b)
                else:
                    x = float((base or {})[d.path]) * (1.0 + rng.normal(0.0, d.a))
                values.append((d.path, float(x)))
            points.append(Point(index, tuple(values)))
            index += 1
    return points
