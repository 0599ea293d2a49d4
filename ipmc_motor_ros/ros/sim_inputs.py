"""What sim_node puts between its commands and the physics: encoder, delay, faults.

:class:`SimInputs` makes them from the node's settings and per-actuator fault parameters:
a new encoder when its settings change (a new history), the command delay of
``fault.command_delay``, the faults injected into the simulator; it says what changed.
No ROS: the node logs the lines it returns.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..model.faults import CommandDelay, FaultyEncoder
from ..settings.sim import SimSettings
from .fault_params import actuator_faults


class SimInputs:
    """The encoder, the command delay and the faults of one sim node."""

    def __init__(self, n: int) -> None:
        self.encoder: Any = None
        self.delay = CommandDelay(0.0, np.zeros(n))
        self.faults_text: str | None = None        # (None: no faults said yet)
        self._encoder_made: Any = None

    def apply(self, s: SimSettings, sim: Any, faults_by_param: Mapping[str, Any],
              names: Sequence[str]) -> tuple[str, str]:
        """Make the encoder, delay and faults of ``s``; return ``(level, line)`` to log."""
        if self._encoder_made != s.encoder:     # (a new encoder: a new history)
            self._encoder_made = s.encoder
            self.encoder = FaultyEncoder(s.encoder_model(), seed=s.encoder_seed + 1)
        faults = s.faults(actuator_faults(faults_by_param, names))
        before = sim.faults
        sim.set_faults(faults)
        self.encoder.set_fault(faults.encoder)
        self.delay.set_delay(faults.command_delay_s)
        text = faults.describe(names)
        said = self.faults_text
        self.faults_text = text
        if faults != before or said is None:
            if text:
                return 'warn', f'faults injected: {text}'
            if said:
                return 'info', 'faults cleared: the motor is healthy'
        return '', ''
