"""The actuators' time series in a bag: what ``ipmc-motor identify`` fits.

A bag of the suite (or of a real rig publishing the same topics) holds, per motor
namespace, ``actuator_voltages`` (the applied voltages), ``actuator_currents`` and,
where measured, ``actuator_curvatures``: ``std_msgs/Float64MultiArray``, one value per
actuator, published together each tick. The n-th message of each topic belongs to the
n-th tick; its log time (sim time under ``use_sim_time``) is the sample's time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..model.identify import DataError, Measurement, measurement
from .errors import BagError
from .reader import BagReader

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
        n = min(len(v) for v in series[ns].values())
        if n == 0:
            raise DataError(f'{path}: {ns or "/"}: the actuator topics hold no messages')
        width = min(len(row) for v in series[ns].values() for row in v[:n])
        arrays = {k: np.array([row[:width] for row in v[:n]], dtype=float)
                  for k, v in series[ns].items()}
        t = np.array(times[ns]['actuator_voltages'][:n], dtype=float) * 1e-9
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
