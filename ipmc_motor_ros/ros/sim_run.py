"""The run sim_node steps: the simulator, its state, the node's simulated time, counts.

:class:`SimRun` advances the model by one publish tick, refuses to go on from a state
this motor cannot reach (``model.scales.implausible``: the physics stops, nothing of it
is published), keeps the node's simulated time monotonic across resets and model
reloads, and counts ticks, physics steps and errors. It says what went wrong as a line
to log; it imports no ROS, so it is tested without a graph (test/ros/test_sim_run.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.errors import SimulationError
from ..model.scales import BackDrive, implausible, state_limits
from ..settings.sim import SimSettings
from .pacing import RateCounter
from .sim_diagnostics import Counters


class SimRun:
    """One sim node's simulator and what it has done since the start."""

    def __init__(self, sim: Any, now_s: float, refused_early: int = 0) -> None:
        self.count = Counters(parameters_refused=refused_early)
        self.ticks, self.steps, self.simulated = (RateCounter(now_s) for _ in 'tsr')
        self.sim_total_s = 0.0               # simulated time of the ticks run
        self._t_offset = self._t_model = 0.0
        self.limits: Any = None
        self.back_drive = BackDrive()
        self.install(sim)

    def install(self, sim: Any) -> None:
        """Step ``sim`` from now on (the start, or a model reloaded); time goes on."""
        self.sim = sim
        self.n = sim.n_actuators
        self.state = sim.state
        self._t_offset += self._t_model
        self._t_model = 0.0
        self.stopped = ''                    # why the physics stopped ('' : it runs)

    @property
    def sim_time_s(self) -> float:
        """Return the node's simulated time (monotonic across resets and reloads)."""
        return self._t_offset + self._t_model

    def apply(self, s: SimSettings) -> None:
        """Take the load and the voltage limit of ``s`` (a new load: a new history)."""
        self.sim.load_torque_nm = s.load_torque_nm
        self.limits = state_limits(self.sim.config, s.load_torque_nm, s.max_voltage_v)
        self.back_drive = BackDrive()

    def step(self, dt_s: float, substeps: int, volts: np.ndarray, tick_s: float) -> str:
        """Advance one tick of ``substeps`` steps of ``dt_s`` at ``volts``.

        Return '' when the tick ran (its state is :attr:`state`), else the error to log:
        a failed step keeps the last state; an implausible state stops the physics
        (:attr:`stopped`) until :meth:`reset`.
        """
        c = self.count
        try:
            self.state = self.sim.advance(dt_s, substeps, volts)
        except SimulationError as exc:
            c.simulation_errors += 1
            c.error(str(exc))
            return f'simulation step failed, state kept: {exc}'
        self._t_model = float(self.sim.time_s)
        why = implausible(self.state, self.limits)
        if why:                              # no motion of this motor: never publish it
            self.stopped = why
            c.simulation_errors += 1
            return (f'physics stopped at t = {self.sim_time_s:.3f} s: {why}; '
                    '~/reset restarts from the initial state')
        self.steps.count += substeps
        self.ticks.count += 1
        self.sim_total_s += tick_s
        return ''

    def reset(self, s: SimSettings) -> str:
        """Go back to the model's initial state (the node's clock never goes back)."""
        before = self._t_model
        self.sim.reset()
        self._t_model = float(self.sim.time_s)
        self._t_offset += before - self._t_model
        self.state = self.sim.state
        self.stopped = ''
        self.apply(s)
        return f'motor reset to its initial state at t = {self.sim_time_s:.3f} s'

    def values(self, s: SimSettings, now_s: float) -> dict[str, Any]:
        """Return the run's diagnostic values: time, rates, load, back-driving."""
        with_load, back_driven = self.back_drive.driven(
            self.sim_time_s, self.state.rotor_angle_rad, s.load_torque_nm,
            self.sim.config.stage_angle_rad)
        self.simulated.count = self.sim_total_s     # (a float count: simulated seconds)
        return {
            'model_config': self.sim.config.name,
            'sim_time_s': self.sim_time_s,
            'physics_rate_hz': self.steps.read(now_s),
            'publish_rate_hz': self.ticks.read(now_s),
            'real_time_factor_target': s.real_time_factor,
            'real_time_factor_achieved': self.simulated.read(now_s),
            # (judged only where a diagnostics second holds a few ticks: at 1e-6 a tick
            # comes every few hours, and its absence from one second says nothing)
            'real_time_factor_measurable': s.real_time_factor * s.publish_rate_hz >= 5.0,
            'load_torque_nm': s.load_torque_nm,
            'rotation_with_load_rad': with_load,
            'back_driven': back_driven,
            'physics_stopped': self.stopped,
        }
