"""The actuators' time series in a bag: what ``ipmc-motor identify`` fits.

A bag of the suite (or of a real rig publishing the same topics) holds, per motor
namespace, ``actuator_voltages`` (the applied voltages), ``actuator_currents`` and,
where measured, ``actuator_curvatures``: ``std_msgs/Float64MultiArray``, one value per
actuator, published together each tick. The voltages' log times (sim time under
``use_sim_time``) are the samples' times; the other topics' messages are paired with them
by log time (:func:`_paired`), so a message lost on one topic drops one sample.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..model.identify import DataError, Measurement, measurement
from ..bag.errors import BagError
from ..bag.reader import BagReader

TOPICS = ('actuator_voltages', 'actuator_currents', 'actuator_curvatures')


def actuator_measurements(path: str | Path,
                          actuators: Sequence[int] | None = None) -> list[Measurement]:
    """Return one :class:`Measurement` per actuator (0-based ``actuators``: all if None).

    DataError naming the problem for a bag without the voltage and current topics, an
    actuator index it does not have, or series that cannot be fitted (``measurement``).
    """
    path = Path(path)
    try:
        with BagReader(path) as bag:
            names = sorted(bag.topics)
            groups: dict[str, dict[str, str]] = {}
            for topic in names:
                ns, _, leaf = topic.rpartition('/')
                if leaf in TOPICS:
                    groups.setdefault(ns, {})[leaf] = topic
            usable = {ns: g for ns, g in groups.items()
                      if 'actuator_voltages' in g and 'actuator_currents' in g}
            if not usable:
                raise DataError(f'{path}: no actuator_voltages and actuator_currents topics '
                                f'(it has: {", ".join(names[:8]) or "none"})')
            series: dict[str, dict[str, list]] = {ns: {k: [] for k in g} for ns, g in
                                                  usable.items()}
            times: dict[str, dict[str, list]] = {ns: {k: [] for k in g} for ns, g in
                                                 usable.items()}
            wanted = {t: (ns, k) for ns, g in usable.items() for k, t in g.items()}
            for msg, decoded in bag.decoded(list(wanted)):
                ns, k = wanted[msg.topic]
                series[ns][k].append(list(decoded.data))
                times[ns][k].append(msg.log_time)
    except BagError as exc:
        raise DataError(str(exc)) from None
    out = []
    for ns in sorted(series):
        if any(len(v) == 0 for v in series[ns].values()):
            raise DataError(f'{path}: {ns or "/"}: the actuator topics hold no messages')
        t, arrays = _paired(series[ns], times[ns])
        if t.size == 0:
            raise DataError(f'{path}: {ns or "/"}: no actuator_currents message within half '
                            'a sample period of an actuator_voltages message')
        width = min(a.shape[1] for a in arrays.values())
        picked = range(width) if actuators is None else actuators
        for a in picked:
            if not 0 <= a < width:
                raise DataError(f'{path}: actuator {a} is not in the bag ({width} actuators: '
                                f'0-{width - 1})')
            cols = {'time_s': t, 'input_voltage_v': arrays['actuator_voltages'][:, a],
                    'current_a': arrays['actuator_currents'][:, a]}
            if 'actuator_curvatures' in arrays:
                cols['curvature_1pm'] = arrays['actuator_curvatures'][:, a]
            out.append(measurement(f'{path.name}{ns}[{a}]', cols))
    return out


def _paired(series: dict[str, list], times: dict[str, list]) -> tuple[np.ndarray, dict]:
    """Return the times and the rows of every channel that belong to one sample.

    The voltages' log times are the samples; each other channel's message nearest in log
    time (after the channel's median lag behind the voltages) within half the median
    sample period is its row: a message lost on one topic drops that sample, it never
    shifts the rest against each other.
    """
    t = np.array(times['actuator_voltages'], dtype=float) * 1e-9
    order = np.argsort(t, kind='stable')
    t = t[order]
    period = float(np.median(np.diff(t))) if t.size > 1 else math.inf
    keep = np.ones(t.size, dtype=bool)
    rows: dict[str, np.ndarray] = {}
    for key, values in series.items():
        width = min(len(r) for r in values)
        arr = np.array([r[:width] for r in values], dtype=float)
        if key == 'actuator_voltages':
            rows[key] = arr[order]
            continue
        tk = np.array(times[key], dtype=float) * 1e-9
        ok = np.argsort(tk, kind='stable')
        tk, arr = tk[ok], arr[ok]
        lag = float(np.median(tk[_nearest(tk, t)] - t))   # the recorder's steady lag
        j = _nearest(tk, t + lag)
        keep &= np.abs(tk[j] - t - lag) <= 0.5 * period
        rows[key] = arr[j]
    return t[keep], {k: v[keep] for k, v in rows.items()}


def _nearest(sorted_t: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Return the index of the value of ``sorted_t`` nearest each of ``t``."""
    if sorted_t.size == 1:
        return np.zeros(t.size, dtype=int)
    j = np.clip(np.searchsorted(sorted_t, t), 1, sorted_t.size - 1)
    return np.where(np.abs(sorted_t[j - 1] - t) <= np.abs(sorted_t[j] - t), j - 1, j)
