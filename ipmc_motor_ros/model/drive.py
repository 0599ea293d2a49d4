"""Drive laws (ROS-free): the paper's open-loop phase voltages, an encoder, closed loop.

* :class:`OpenLoopDrive`: eq (7), ``U_k = U sin(2 pi t/Ts + phi_k)`` with a ramp-in, a
  direction (phase order: ``-1`` plays the sequence backwards in time) and a voltage limit.
* :class:`OpenLoopPhase`: the open-loop drive's phase for commanded speeds and positions
  (a new speed never jumps the phase; a position stops at a stage boundary).
* :class:`Encoder`: an incremental encoder on the rotor (counts per revolution, optional
  Gaussian count noise from a seeded generator, filtered velocity estimate).
* :class:`ClosedLoopDrive`: commutation on the encoder (paper section 3.3): the stage
  changes when the tooth reaches the handoff position instead of at fixed times; position
  mode (go to an angle and hold) and velocity mode (a position reference moving at the
  commanded speed, clamped to what the actuators deliver).

Stage groups: in stage 0 (the positive half of eq 7's sine) actuator k bends forward, i.e.
pushes, iff ``p_k cos(phi_k) > 0`` (``p_k`` its mounting polarity); the others bend clear.
A pushing actuator gets ``+p_k U``, a clearing one ``-p_k U``.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .errors import ConfigError, SimulationError
from .motor import MotorConfig

DEFAULT_PHASES_RAD = (0.0, math.pi, math.pi, 0.0)


def _finite(name: str, value: float, low: float | None = None,
            high: float | None = None) -> float:
    x = float(value)
    if not math.isfinite(x) or (low is not None and x < low) or (high is not None and x > high):
        raise ConfigError(f'{name} = {value!r} is out of range [{low}, {high}]')
    return x


class OpenLoopDrive:
    """Eq (7) phase voltages, ramped in and limited."""

    def __init__(self, amplitude_v: float = 1.0, period_s: float = 12.5,
                 phase_offsets_rad: Sequence[float] = DEFAULT_PHASES_RAD, direction: int = 1,
                 ramp_s: float = 0.0, max_voltage_v: float = 2.5):
        self.max_voltage_v = _finite('max_voltage_v', max_voltage_v, 0.0, 10.0)
        self.amplitude_v = _finite('amplitude_v', amplitude_v, 0.0, 10.0)
        self.period_s = _finite('period_s', period_s, 1e-3, 3600.0)
        self.ramp_s = _finite('ramp_s', ramp_s, 0.0, 3600.0)
        if direction not in (1, -1):
            raise ConfigError(f'direction = {direction!r} must be +1 or -1')
        self.direction = int(direction)
        self.phase_offsets_rad = np.array([_finite('phase_offset', p, -10.0, 10.0)
                                           for p in phase_offsets_rad])
        self.saturated = False

    @classmethod
    def from_config(cls, config: MotorConfig, **overrides: float) -> 'OpenLoopDrive':
        """Return the paper's drive of ``config`` (its DriveDefaults), with overrides."""
        d = config.drive
        kw = dict(amplitude_v=d.amplitude_v, period_s=d.period_s,
                  phase_offsets_rad=d.phase_offsets_rad, max_voltage_v=d.max_voltage_v)
        kw.update(overrides)
        return cls(**kw)

    @property
    def n_phases(self) -> int:
        """Return the number of phases."""
        return int(self.phase_offsets_rad.size)

    def voltages(self, t_s: float) -> np.ndarray:
        """Return the phase voltages at time ``t_s`` (V), shape (N,)."""
        ramp = 1.0 if self.ramp_s <= 0.0 else min(1.0, max(0.0, t_s / self.ramp_s))
        wt = 2.0 * math.pi * t_s / self.period_s * self.direction
        u = ramp * self.amplitude_v * np.sin(wt + self.phase_offsets_rad)
        lim = self.max_voltage_v
        self.saturated = bool(np.any(np.abs(u) > lim))
        return np.clip(u, -lim, lim)

    def series(self, n_steps: int, dt_s: float) -> np.ndarray:
        """Return (n_steps, N) voltages sampled at the step midpoints (for batch runs)."""
        t = (np.arange(n_steps) + 0.5) * dt_s
        ramp = np.ones_like(t) if self.ramp_s <= 0 else np.clip(t / self.ramp_s, 0.0, 1.0)
        wt = 2.0 * np.pi * t / self.period_s * self.direction
        u = (ramp * self.amplitude_v)[:, None] * np.sin(wt[:, None]
                                                        + self.phase_offsets_rad[None, :])
        return np.clip(u, -self.max_voltage_v, self.max_voltage_v)


class OpenLoopPhase:
    """The open-loop drive's phase, integrated so that a new speed never jumps the phase.

    ``t_eff`` is the time fed to the eq (7) waveform of period ``period_s``: it runs at
    ``rate`` = period_s / Ts_commanded (1 = the paper's drive, 0 = stopped) and stops at
    ``stop_at`` (a stage boundary, where eq (7) with phases 0/pi gives 0 V) for a position
    command. One stage (``stage_angle`` of rotor travel) is half a period.
    """

    def __init__(self, period_s: float, stage_angle_rad: float):
        self.period_s = period_s
        self.stage_angle_rad = stage_angle_rad
        self.t_eff = 0.0
        self.rate = 1.0
        self.stop_at: float | None = None
        self._last: float | None = None

    def advance(self, t_s: float) -> float:
        """Advance to the clock time ``t_s`` and return the waveform time."""
        if self._last is None or t_s < self._last:
            self._last = t_s
        dt = t_s - self._last
        self._last = t_s
        step = self.rate * dt
        if self.stop_at is not None:
            gap = self.stop_at - self.t_eff
            step = max(-abs(step), min(abs(step), gap)) if gap else 0.0
        self.t_eff += step
        return self.t_eff

    def hold(self, t_s: float) -> None:
        """Let clock time pass without advancing the phase (drive disabled)."""
        self._last = t_s

    def with_period(self, period_s: float) -> 'OpenLoopPhase':
        """Return a fresh phase (rate 1, no stop) at another period, same waveform point.

        The waveform point and the clock time carry over, so a period change never jumps
        the voltages.
        """
        new = OpenLoopPhase(period_s, self.stage_angle_rad)
        new.t_eff = self.t_eff * period_s / self.period_s
        new._last = self._last
        return new

    def open_loop_angle(self) -> float:
        """Return the rotor angle the open-loop drive has stepped to (dead reckoning)."""
        return self.t_eff / (0.5 * self.period_s) * self.stage_angle_rad

    def set_speed(self, speed_radps: float, min_period_s: float) -> float:
        """Step at ``|speed|`` (sign ignored here), not faster than ``min_period_s``."""
        self.stop_at = None
        if speed_radps == 0.0:
            self.rate = 0.0
            return math.inf
        ts = max(2.0 * self.stage_angle_rad / abs(speed_radps), min_period_s)
        self.rate = self.period_s / ts
        return ts

    def set_position(self, angle_rad: float, min_period_s: float, period_s: float) -> None:
        """Step to the stage boundary nearest ``angle_rad`` at the period ``period_s``."""
        stages = round(angle_rad / self.stage_angle_rad)
        self.stop_at = stages * 0.5 * self.period_s
        self.rate = self.period_s / max(period_s, min_period_s)


class Encoder:
    """Incremental rotor encoder: quantised angle and a filtered velocity estimate."""

    def __init__(self, counts_per_rev: int = 4096, noise_counts: float = 0.0, seed: int = 0,
                 velocity_filter_s: float = 0.05):
        if isinstance(counts_per_rev, bool) or not isinstance(counts_per_rev, int) \
                or not 4 <= counts_per_rev <= 1 << 24:
            raise ConfigError(f'counts_per_rev = {counts_per_rev!r} is out of range [4, 2^24]')
        self.counts_per_rev = counts_per_rev
        self.noise_counts = _finite('noise_counts', noise_counts, 0.0, 1e6)
        self.velocity_filter_s = _finite('velocity_filter_s', velocity_filter_s, 0.0, 100.0)
        self._rng = np.random.default_rng(seed)
        self._seed = seed
        self.reset()

    def reset(self) -> None:
        """Forget the history (and restart the noise sequence)."""
        self._rng = np.random.default_rng(self._seed)
        self._last: tuple[float, float] | None = None
        self._velocity = 0.0

    @property
    def resolution_rad(self) -> float:
        """Return one count in radians."""
        return 2.0 * math.pi / self.counts_per_rev

    def count(self, angle_rad: float) -> int:
        """Return the (noisy) count for a true angle."""
        c = angle_rad / self.resolution_rad
        if self.noise_counts > 0.0:
            c += self._rng.normal(0.0, self.noise_counts)
        return int(math.floor(c + 0.5))

    def read(self, angle_rad: float, t_s: float) -> tuple[float, float]:
        """Return (quantised angle rad, velocity estimate rad/s) at time ``t_s``."""
        if not (math.isfinite(angle_rad) and math.isfinite(t_s)):
            raise SimulationError(f'encoder read with non-finite angle/time {angle_rad}, {t_s}')
        pos = self.count(angle_rad) * self.resolution_rad
        if self._last is not None and t_s > self._last[0]:
            dt = t_s - self._last[0]
            raw = (pos - self._last[1]) / dt
            a = 1.0 if self.velocity_filter_s <= 0.0 else min(1.0, dt / self.velocity_filter_s)
            self._velocity += a * (raw - self._velocity)
        self._last = (t_s, pos)
        return pos, self._velocity


def push_groups(config: MotorConfig) -> np.ndarray:
    """Return the stage group (0 or 1) of each actuator: 0 pushes in stage 0."""
    pol = np.array(config.stator.polarity, dtype=float)
    phases = np.array(config.drive.phase_offsets_rad, dtype=float)
    return np.where(pol * np.cos(phases) > 0.0, 0, 1)


COMMANDS = ('position', 'velocity')


class ClosedLoopDrive:
    """Encoder commutation with a position servo (position mode) or a moving reference.

    The stage index is ``floor((angle + advance) / stage_angle)`` and never decreases (so a
    rotor pushed back by a load does not make the stages chatter). After a switch the
    previous pushers keep pushing for ``handoff_overlap_s`` so the tooth is never left
    without support while the new pushers bend in. Within the last stage before the target
    the pushers' voltage comes from a PI law on the angle error; the clearing actuators keep
    ``-p_k U``. Rotation is forward only (the pawl-like strips push one way).
    """

    def __init__(self, config: MotorConfig, amplitude_v: float = 1.0,
                 max_voltage_v: float = 2.5, command: str = 'position',
                 kp_v_per_rad: float = 1.5, ki_v_per_rad_s: float = 0.1,
                 kd_v_per_radps: float = 4.0,
                 advance_rad: float = 0.0, handoff_overlap_s: float = 1.0,
                 max_speed_radps: float = 0.5):
        if command not in COMMANDS:
            raise ConfigError(f'command = {command!r}; allowed: {list(COMMANDS)}')
        self.config = config
        self.command = command
        self.max_voltage_v = _finite('max_voltage_v', max_voltage_v, 0.0, 10.0)
        self.amplitude_v = min(_finite('amplitude_v', amplitude_v, 0.0, 10.0),
                               self.max_voltage_v)
        self.kp_v_per_rad = _finite('kp_v_per_rad', kp_v_per_rad, 0.0, 1e4)
        self.ki_v_per_rad_s = _finite('ki_v_per_rad_s', ki_v_per_rad_s, 0.0, 1e4)
        self.kd_v_per_radps = _finite('kd_v_per_radps', kd_v_per_radps, 0.0, 1e4)
        self.advance_rad = _finite('advance_rad', advance_rad, -1.0, 1.0)
        self.handoff_overlap_s = _finite('handoff_overlap_s', handoff_overlap_s, 0.0, 60.0)
        self.max_speed_radps = _finite('max_speed_radps', max_speed_radps, 0.0, 100.0)
        self.stage_angle_rad = config.stage_angle_rad
        self.polarity = np.array(config.stator.polarity, dtype=float)
        self.groups = push_groups(config)
        self.reset()

    def reset(self, angle_rad: float = 0.0) -> None:
        """Restart from rest at ``angle_rad`` with the target where the rotor is."""
        self.stage = int(math.floor((angle_rad + self.advance_rad) / self.stage_angle_rad))
        self._switch_time: float | None = None
        self._target = float(angle_rad)
        self._velocity = 0.0
        self._ref_time: float | None = None
        self._integral = 0.0
        self._last_t: float | None = None
        self.saturated = False

    @property
    def target_rad(self) -> float:
        """Return the current position reference (rad)."""
        return self._target

    def set_position_target(self, angle_rad: float) -> None:
        """Go to ``angle_rad`` and hold (position mode)."""
        self._target = _finite('position target', angle_rad, -1e6, 1e6)
        self._velocity = 0.0
        self._ref_time = None

    def set_velocity_target(self, speed_radps: float) -> None:
        """Turn at ``speed_radps`` (forward only; clamped to ``max_speed_radps``)."""
        v = _finite('velocity target', speed_radps, -1e3, 1e3)
        self._velocity = min(max(v, 0.0), self.max_speed_radps)
        self._ref_time = None

    def voltages(self, t_s: float, encoder_angle_rad: float,
                 encoder_speed_radps: float = 0.0) -> np.ndarray:
        """Return the phase voltages for the encoder reading at time ``t_s``."""
        if not (math.isfinite(t_s) and math.isfinite(encoder_angle_rad)
                and math.isfinite(encoder_speed_radps)):
            raise SimulationError('closed-loop drive got a non-finite time, angle or speed')
        dt = 0.0 if self._last_t is None else max(0.0, t_s - self._last_t)
        self._last_t = t_s
        if self.command == 'velocity':
            if self._ref_time is None:
                self._ref_time = t_s
                self._target = max(self._target, encoder_angle_rad)
            self._target += self._velocity * dt
        phi = encoder_angle_rad
        stage_now = int(math.floor((phi + self.advance_rad) / self.stage_angle_rad))
        if stage_now > self.stage:
            self.stage = stage_now
            self._switch_time = t_s
        target_stage = int(math.floor((self._target + self.advance_rad)
                                      / self.stage_angle_rad))
        error = self._target - phi
        u_amp = self.amplitude_v
        if target_stage > self.stage:
            push = u_amp                    # the target is beyond this stage: full push
            self._integral = 0.0
        else:
            self._integral += error * dt
            lim_i = self.max_voltage_v / max(self.ki_v_per_rad_s, 1e-12)
            self._integral = min(max(self._integral, -lim_i), lim_i)
            push = (self.kp_v_per_rad * error + self.ki_v_per_rad_s * self._integral
                    - self.kd_v_per_radps * (encoder_speed_radps - self._velocity))
        lim = self.max_voltage_v
        self.saturated = abs(push) > lim
        push = min(max(push, -lim), lim)
        active = self.stage % 2
        u = np.empty(self.polarity.size)
        overlap = (self._switch_time is not None
                   and t_s - self._switch_time < self.handoff_overlap_s)
        for k in range(u.size):
            if self.groups[k] == active:
                u[k] = self.polarity[k] * push
            elif overlap:
                # the previous pushers keep holding the tooth while the new ones bend in:
                # at full voltage while a position target lies beyond this stage (and
                # always in velocity mode), with the servo's voltage once the target lies
                # in this stage (full voltage would push the rotor past it)
                settling = self.command == 'position' and target_stage <= self.stage
                u[k] = self.polarity[k] * (max(push, 0.0) if settling else u_amp)
            else:
                u[k] = -self.polarity[k] * u_amp     # bend clear
        return np.clip(u, -lim, lim)
