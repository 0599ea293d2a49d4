"""One point of a study: its motor config, its run, its metrics (never raises).

The run is the motor's open-loop drive (its ``drive:`` section, as varied) for the study's
duration from the motor's initial state; the metrics are what a designer compares.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..model.config import load_yaml
from ..model.errors import ConfigError
from ..model.motor_config import (
    MotorConfig,
    config_from_mapping,
    motor_config_path,
    resolve_reference,
)
from .spec import ACTUATOR_CONSTANTS, Point, StudyError, StudySpec

#: The metric columns of a point, in table order (SI units in the names).
METRICS = ('stages_expected', 'stages_made', 'stages_missed', 'mean_speed_radps',
           'steady_speed_radps',
           'peak_current_a', 'rms_current_a', 'electrical_energy_j',
           'energy_per_stage_j', 'deepest_penetration_m', 'contact_failures',
           'initial_angle_deg', 'failed', 'error')


@dataclass(frozen=True)
class BaseDocuments:
    """The parsed YAML of a study's base motor: the motor's, its actuator's and mechanics'.

    Sent to the workers with the points, so that a worker reads no config file: a remote
    host needs the package, not the client's files at the client's paths.
    """

    motor: Mapping[str, Any]
    actuator: Mapping[str, Any]
    mechanics: Mapping[str, Any]
    base_dir: Path
    source: str

    def identity(self) -> str:
        """Return a digest of the three documents (a resumed study must have the same)."""
        text = json.dumps([self.motor, self.actuator, self.mechanics], sort_keys=True,
                          default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def base_documents(spec: StudySpec) -> BaseDocuments:
    """Read the study's base motor YAML and the actuator and mechanics YAML it names."""
    where = Path(spec.source).name or spec.name
    try:
        path = motor_config_path(spec.model_config)
        motor = load_yaml(path)
        docs = []
        for key, default in (('actuator', 'actuator.yaml'), ('mechanics', 'mechanics.yaml')):
            section = motor.get(key, {}) if isinstance(motor, Mapping) else {}
            name = section.get('config', default) if isinstance(section, Mapping) else default
            docs.append(load_yaml(resolve_reference(path.parent, str(name))))
    except (ConfigError, OSError) as exc:
        raise StudyError(f'{where}: model_config {spec.model_config!r}: {exc}') from None
    return BaseDocuments(motor, docs[0], docs[1], path.parent, str(path))


def _slot(doc: Any, path: str, keys: list[str], where: str) -> tuple[Any, str]:
    node = doc
    for k in keys[:-1]:
        if not isinstance(node, Mapping) or k not in node:
            raise StudyError(f'{where}: unknown parameter path {path!r} (no {k!r})')
        node = node[k]
    last = keys[-1]
    if not isinstance(node, Mapping) or last not in node:
        raise StudyError(f'{where}: unknown parameter path {path!r} (no {last!r})')
    value = node[last]
    if isinstance(value, Mapping) or isinstance(value, bool) or isinstance(value, str):
        raise StudyError(f'{where}: {path!r} is not a number or a list of numbers')
    return node, last


def check_paths(spec: StudySpec, docs: BaseDocuments) -> None:
    """Refuse a path that names nothing numeric in the base YAML (StudyError naming it)."""
    where = Path(spec.source).name or spec.name
    for path in spec.parameters:
        if path.startswith(ACTUATOR_CONSTANTS):
            _slot(docs.actuator, path, ['constants', path[len(ACTUATOR_CONSTANTS):]], where)
        else:
            _slot(docs.motor, path, path.split('.'), where)


def base_values(spec: StudySpec, docs: BaseDocuments) -> dict[str, float]:
    """Return the base motor's value of every varied path (the first entry of a list)."""
    out = {}
    for path in spec.parameters:
        if path.startswith(ACTUATOR_CONSTANTS):
            node, key = _slot(docs.actuator, path,
                              ['constants', path[len(ACTUATOR_CONSTANTS):]], spec.name)
        else:
            node, key = _slot(docs.motor, path, path.split('.'), spec.name)
        v = node[key]
        out[path] = float(v[0] if isinstance(v, list) else v)
    return out


def _set(doc: Any, keys: list[str], value: Any) -> None:
    node = doc
    for k in keys[:-1]:
        node = node[k]
    old = node[keys[-1]]
    if isinstance(old, list):
        node[keys[-1]] = [value] * len(old)
    elif isinstance(old, int) and float(value).is_integer():
        node[keys[-1]] = int(value)
    else:
        node[keys[-1]] = value


def point_config(docs: BaseDocuments, point: Point) -> MotorConfig:
    """Return the motor config of ``point`` (ConfigError when the model refuses a value)."""
    motor = copy.deepcopy(dict(docs.motor))
    actuator = docs.actuator
    for path, value in point.values:
        if path.startswith(ACTUATOR_CONSTANTS):
            if actuator is docs.actuator:
                actuator = copy.deepcopy(dict(docs.actuator))
            _set(actuator, ['constants', path[len(ACTUATOR_CONSTANTS):]], value)
        else:
            _set(motor, path.split('.'), value)
    return config_from_mapping(motor, base_dir=docs.base_dir, source=docs.source,
                               actuator_data=actuator, mechanics_data=docs.mechanics)


def check_points(spec: StudySpec, docs: BaseDocuments, points: list[Point]) -> list[int]:
    """Build every point's config before anything runs; StudyError names the first refusal.

    Return every point's count of time steps (what its run costs).
    """
    steps = []
    for p in points:
        try:
            config = point_config(docs, p)
        except ConfigError as exc:
            values = ', '.join(f'{k} = {v:g}' for k, v in p.values)
            raise StudyError(f'point {p.index} ({values}): the model refuses it: {exc}') \
                from None
        steps.append(step_count(spec.duration_of(config.drive.period_s), config.time_step_s))
    return steps


def step_count(duration_s: float, time_step_s: float) -> int:
    """Return the time steps of a run of ``duration_s``."""
    return max(1, int(round(duration_s / time_step_s)))


def measure(config: MotorConfig, duration_s: float, cache_dir: str | None,
            start: str) -> dict[str, Any]:
    """Run ``config``'s open-loop drive for ``duration_s``; return the metrics."""
    from ..model.characterize import check_contact
    from ..model.drive import OpenLoopDrive
    from ..model.motor import MotorSimulator, simulator_started_clear

    if start == 'clear':
        sim = simulator_started_clear(config, cache_dir=cache_dir)
    else:
        sim = MotorSimulator(config, cache_dir=cache_dir)
    drive = OpenLoopDrive.from_config(config)
    dt = config.time_step_s
    n = step_count(duration_s, dt)
    start = sim.state.rotor_angle_rad
    trace = sim.run(drive.series(n, dt), dt)
    net = float(trace['rotor_angle_rad'][-1] - start)
    stage = config.stage_angle_rad
    expected = int(math.floor(2.0 * n * dt / config.drive.period_s + 1e-9))
    made = max(int(round(net / stage)), 0)
    current = trace['current_a']
    energy = sim.energy().electrical_input_j
    stats = sim.contact_stats
    out: dict[str, Any] = {
        'stages_expected': expected, 'stages_made': made,
        'stages_missed': max(expected - made, 0),
        'mean_speed_radps': net / (n * dt),
        'steady_speed_radps': _steady_speed(trace['rotor_angle_rad'], config, n, dt),
        'peak_current_a': float(np.max(np.abs(current))),
        'rms_current_a': float(np.sqrt(np.mean(current ** 2))),
        'electrical_energy_j': float(energy),
        'energy_per_stage_j': float(energy) / made if made else math.nan,
        'deepest_penetration_m': float(sim.deepest_penetration_m),
        'contact_failures': int(stats['solver_failures'] + stats['region_exits']),
        'initial_angle_deg': math.degrees(sim.config.rotor_dynamics.initial_angle_rad),
        'failed': False, 'error': ''}
    try:
        check_contact(sim, f'{duration_s:g} s')
    except Exception as exc:  # noqa: BLE001  (the run is measured but no data point)
        out['failed'], out['error'] = True, str(exc)
    return out


def _steady_speed(angle: np.ndarray, config: MotorConfig, n: int, dt: float) -> float:
    """Return the mean speed after the first stage (the start's transient left out)."""
    first = int(round(0.5 * config.drive.period_s / dt))
    if first >= n:
        return math.nan
    return float(angle[-1] - angle[first - 1]) / ((n - first) * dt)


#: The integer metrics (-1 in a failed point's row, NaN in the others).
_COUNTS = ('stages_expected', 'stages_made', 'stages_missed', 'contact_failures')


def failed_row(point: Point, error: str) -> dict[str, Any]:
    """Return the row of a point that could not be measured."""
    row: dict[str, Any] = {'index': point.index, **point.as_dict()}
    row.update({m: (-1 if m in _COUNTS else math.nan) for m in METRICS})
    row.update(failed=True, error=error)
    return row


def evaluate(spec: StudySpec, docs: BaseDocuments, point: Point,
             cache_dir: str | None = None) -> dict[str, Any]:
    """Return the table row of ``point``: its index, values and metrics; never raises."""
    row: dict[str, Any] = {'index': point.index, **point.as_dict()}
    try:
        config = point_config(docs, point)
        row.update(measure(config, spec.duration_of(config.drive.period_s), cache_dir,
                           spec.start))
    except Exception as exc:  # noqa: BLE001  (a failed point is recorded, the study goes on)
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        at = f' (at {Path(last[0].filename).name}:{last[0].lineno})' if last else ''
        row = failed_row(point, f'{type(exc).__name__}: {exc}{at}')
    return row


def evaluate_all(spec: StudySpec, docs: BaseDocuments, points: list[Point],
                 cache_dir: str | None = None) -> list[dict[str, Any]]:
    """Return the rows of ``points``, evaluated one after the other (one task of a study)."""
    return [evaluate(spec, docs, p, cache_dir) for p in points]
