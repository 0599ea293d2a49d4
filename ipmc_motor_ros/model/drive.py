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
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from .errors import ConfigError, SimulationError, excerpt
from .limits import (
    AMPLITUDE_RANGE_V,
    COMMUTATION_ADVANCE_RANGE_RAD,
    DRIVE_PERIOD_RANGE_S,
    ENCODER_COUNTS_RANGE,
    ENCODER_FILTER_RANGE_S,
    ENCODER_NOISE_RANGE_COUNTS,
    HANDOFF_OVERLAP_RANGE_S,
    PHASE_OFFSET_RANGE_RAD,
    RAMP_RANGE_S,
    SERVO_GAIN_RANGE,
    SPEED_LIMIT_RANGE_RADPS,
    STALL_TIMEOUT_RANGE_S,
    VOLTAGE_LIMIT_RANGE_V,
)
from .motor_config import ClosedLoopGains, MotorConfig
from .trajectory import TrackingStats, Trajectory, TrajectoryError


def _finite(name: str, value: float, low: float | None = None,
            high: float | None = None) -> float:
    """Return ``value`` as a finite float in [low, high], else ConfigError naming it."""
    x = float(value)
    if not math.isfinite(x) or (low is not None and x < low) or (high is not None and x > high):
        raise ConfigError(f'{name} = {excerpt(value)} is out of range [{low}, {high}]')
    return x


class OpenLoopDrive:
    """Eq (7) phase voltages, ramped in and limited."""

    def __init__(self, amplitude_v: float, period_s: float,
                 phase_offsets_rad: Sequence[float], max_voltage_v: float,
                 direction: int = 1, ramp_s: float = 0.0):
        self.max_voltage_v = _finite('max_voltage_v', max_voltage_v, *VOLTAGE_LIMIT_RANGE_V)
        self.amplitude_v = _finite('amplitude_v', amplitude_v, *AMPLITUDE_RANGE_V)
        self.period_s = _finite('period_s', period_s, *DRIVE_PERIOD_RANGE_S)
        self.ramp_s = _finite('ramp_s', ramp_s, *RAMP_RANGE_S)
        if direction not in (1, -1):
            raise ConfigError(f'direction = {excerpt(direction)} must be +1 or -1')
        self.direction = int(direction)
        self.phase_offsets_rad = np.array([_finite('phase_offset', p, *PHASE_OFFSET_RANGE_RAD)
                                           for p in phase_offsets_rad])
        self.saturated = False

    @classmethod
    def from_config(cls, config: MotorConfig, **overrides: Any) -> 'OpenLoopDrive':
        """Return the paper's drive of ``config`` (its ``drive:``), with overrides."""
        d = config.drive
        kw: dict[str, Any] = dict(amplitude_v=d.amplitude_v, period_s=d.period_s,
                                  phase_offsets_rad=d.phase_offsets_rad,
                                  max_voltage_v=d.max_voltage_v)
        kw.update(overrides)
        return cls(**kw)

    @classmethod
    def from_settings(cls, settings: DriveSettings, sign: int = 1) -> OpenLoopDrive:
        """Return the open loop of drive ``settings`` (``sign`` -1: the phase order reversed)."""
        s = settings
        return cls(amplitude_v=s.amplitude_v, period_s=s.period_s,
                   phase_offsets_rad=s.phase_offsets_rad, max_voltage_v=s.max_voltage_v,
                   direction=sign * s.direction, ramp_s=s.ramp_s)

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
        return np.asarray(np.clip(u, -lim, lim), dtype=float)

    def series(self, n_steps: int, dt_s: float) -> np.ndarray:
        """Return (n_steps, N) voltages sampled at the step midpoints (for batch runs)."""
        t = (np.arange(n_steps) + 0.5) * dt_s
        ramp = np.ones_like(t) if self.ramp_s <= 0 else np.clip(t / self.ramp_s, 0.0, 1.0)
        wt = 2.0 * np.pi * t / self.period_s * self.direction
        u = (ramp * self.amplitude_v)[:, None] * np.sin(wt[:, None]
                                                        + self.phase_offsets_rad[None, :])
        return np.asarray(np.clip(u, -self.max_voltage_v, self.max_voltage_v), dtype=float)


#: A rotor within this fraction of a stage past a boundary counts as at it (align).
ALIGN_EPS = 0.05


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

    def align(self, angle_rad: float, direction: int = 1) -> None:
        """Put the waveform at the stage boundary of ``angle_rad`` (the rotor's angle).

        For a switch into the open loop: the waveform continues from where the rotor is
        (the stage it is in, from its start), not from where the open loop left off
        before, and the clock restarts at the next :meth:`advance` (no jump).
        ``direction`` is the open loop's phase order. The tilted strips turn the rotor
        forward in either order, but the reversed order loses its first stage: there the
        waveform runs one stage ahead of the rotor (the voltages repeat every two stages,
        so ahead or behind is the same).
        """
        stages = math.floor(angle_rad / self.stage_angle_rad + ALIGN_EPS)
        if direction == -1:
            stages += 1
        self.t_eff = stages * 0.5 * self.period_s
        self._last = None
        if self.stop_at is not None and self.rate == 0.0:
            self.stop_at = None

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

    def __init__(self, counts_per_rev: int, velocity_filter_s: float,
                 noise_counts: float = 0.0, seed: int = 0):
        lo, hi = ENCODER_COUNTS_RANGE
        if isinstance(counts_per_rev, bool) or not isinstance(counts_per_rev, int) \
                or not lo <= counts_per_rev <= hi:
            raise ConfigError(f'counts_per_rev = {excerpt(counts_per_rev)} is out of range '
                              f'[{lo}, {hi}]')
        self.counts_per_rev = counts_per_rev
        self.noise_counts = _finite('noise_counts', noise_counts, *ENCODER_NOISE_RANGE_COUNTS)
        self.velocity_filter_s = _finite('velocity_filter_s', velocity_filter_s,
                                         *ENCODER_FILTER_RANGE_S)
        self._rng = np.random.default_rng(seed)
        self._seed = seed
        self.reset()

    def reset(self) -> None:
        """Forget the history (and restart the noise sequence)."""
        self._rng = np.random.default_rng(self._seed)
        self._last: tuple[float, float] | None = None
        self._velocity = 0.0

    @property
    def seed(self) -> int:
        """Return the seed of the encoder's noise."""
        return self._seed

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
        return self.read_count(self.count(angle_rad), t_s)

    def read_count(self, count: int, t_s: float) -> tuple[float, float]:
        """Return (angle, velocity estimate) for a ``count`` read at ``t_s`` (no noise added)."""
        pos = count * self.resolution_rad
        if self._last is not None and t_s > self._last[0]:
            dt = t_s - self._last[0]
            raw = (pos - self._last[1]) / dt
            a = 1.0 if self.velocity_filter_s <= 0.0 else min(1.0, dt / self.velocity_filter_s)
            self._velocity += a * (raw - self._velocity)
        self._last = (t_s, pos)
        return pos, self._velocity


class StallDetector:
    """Closed loop: a rotor that does not advance toward its target is stalled.

    While the target lies more than ``progress_rad`` ahead of the encoder, the encoder
    must gain ``progress_rad`` on the best angle it had within every ``timeout_s``;
    otherwise :meth:`update` says stalled. A rotor at its target (within ``progress_rad``)
    restarts the watch. ``timeout_s = 0``: never stalled.
    """

    def __init__(self, timeout_s: float, progress_rad: float):
        self.timeout_s = _finite('stall_timeout_s', timeout_s, *STALL_TIMEOUT_RANGE_S)
        self.progress_rad = _finite('stall progress_rad', progress_rad, 0.0, 1e3)
        self.reset()

    def reset(self) -> None:
        """Forget the watch (a new command)."""
        self._t0: float | None = None
        self._best = -math.inf
        self.stalled_for_s = 0.0

    def update(self, t_s: float, angle_rad: float, target_rad: float) -> bool:
        """Return whether the rotor is stalled at time ``t_s`` (encoder and target angle)."""
        if self.timeout_s <= 0.0 or target_rad - angle_rad <= self.progress_rad:
            self.reset()
            return False
        if self._t0 is None or angle_rad >= self._best + self.progress_rad:
            self._t0, self._best = t_s, angle_rad
            self.stalled_for_s = 0.0
            return False
        self.stalled_for_s = t_s - self._t0
        return self.stalled_for_s >= self.timeout_s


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

    def __init__(self, config: MotorConfig, command: str, amplitude_v: float,
                 max_voltage_v: float, gains: ClosedLoopGains, max_speed_radps: float):
        if command not in COMMANDS:
            raise ConfigError(f'command = {excerpt(command)}; allowed: {list(COMMANDS)}')
        self.config = config
        self.command = command
        self.max_voltage_v = _finite('max_voltage_v', max_voltage_v, *VOLTAGE_LIMIT_RANGE_V)
        self.amplitude_v = min(_finite('amplitude_v', amplitude_v, *AMPLITUDE_RANGE_V),
                               self.max_voltage_v)
        g = gains
        self.kp_v_per_rad = _finite('kp_v_per_rad', g.kp_v_per_rad, *SERVO_GAIN_RANGE)
        self.ki_v_per_rad_s = _finite('ki_v_per_rad_s', g.ki_v_per_rad_s, *SERVO_GAIN_RANGE)
        self.kd_v_per_radps = _finite('kd_v_per_radps', g.kd_v_per_radps, *SERVO_GAIN_RANGE)
        self.advance_rad = _finite('advance_rad', g.advance_rad,
                                   *COMMUTATION_ADVANCE_RANGE_RAD)
        self.handoff_overlap_s = _finite('handoff_overlap_s', g.handoff_overlap_s,
                                         *HANDOFF_OVERLAP_RANGE_S)
        self.max_speed_radps = _finite('max_speed_radps', max_speed_radps,
                                       *SPEED_LIMIT_RANGE_RADPS)
        self.stage_angle_rad = config.stage_angle_rad
        self.polarity = np.array(config.stator.polarity, dtype=float)
        self.groups = push_groups(config)
        self.reset()

    @classmethod
    def from_config(cls, config: MotorConfig, command: str,
                    **overrides: Any) -> 'ClosedLoopDrive':
        """Return ``config``'s closed loop (its ``drive:`` and gains), with overrides.

        ``overrides`` may name any constructor argument or any ClosedLoopGains field.
        """
        d = config.drive
        gain_names = set(ClosedLoopGains.__dataclass_fields__)
        gains = replace(d.closed_loop, **{k: v for k, v in overrides.items()
                                          if k in gain_names})
        kw: dict[str, Any] = dict(amplitude_v=d.amplitude_v, max_voltage_v=d.max_voltage_v,
                                  max_speed_radps=d.max_speed_radps, gains=gains)
        kw.update({k: v for k, v in overrides.items() if k not in gain_names})
        return cls(config, command, **kw)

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

    def set_reference(self, angle_rad: float, speed_radps: float) -> None:
        """Follow a moving reference (position mode); its speed is the D term's feed-forward."""
        self._target = _finite('position reference', angle_rad, -1e6, 1e6)
        v = _finite('reference speed', speed_radps, -1e3, 1e3)
        self._velocity = min(max(v, 0.0), self.max_speed_radps)

    def hold_at(self, angle_rad: float) -> None:
        """Hold at ``angle_rad`` (the servo's target there, at rest, its integral cleared)."""
        self._target = _finite('hold angle', angle_rad, -1e6, 1e6)
        self._velocity = 0.0
        self._ref_time = None
        self._integral = 0.0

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
                settling = ((self.command == 'position' or self._velocity == 0.0)
                            and target_stage <= self.stage)
                u[k] = self.polarity[k] * (max(push, 0.0) if settling else u_amp)
            else:
                u[k] = -self.polarity[k] * u_amp     # bend clear
        return np.clip(u, -lim, lim)


MODES = ('open_loop', 'closed_loop')


@dataclass(frozen=True)
class DriveSettings:
    """What a driver is set to (driver_node's parameters, in SI units)."""

    mode: str                    # one of MODES
    command: str                 # one of COMMANDS: what a setpoint means
    amplitude_v: float
    period_s: float
    min_period_s: float
    phase_offsets_rad: tuple[float, ...]
    direction: int               # +1 or -1: phase order of the open loop
    ramp_s: float
    max_voltage_v: float
    max_speed_radps: float
    gains: ClosedLoopGains
    encoder_timeout_s: float     # closed loop: no reading for this long -> 0 V (0: off)
    stall_timeout_s: float = 0.0  # closed loop: no progress for this long -> stalled (0: off)

    @classmethod
    def from_config(cls, config: MotorConfig, *, mode: str, command: str, direction: int,
                    ramp_s: float, encoder_timeout_s: float,
                    **overrides: Any) -> 'DriveSettings':
        """Return ``config``'s drive (its ``drive:`` section) in ``mode``, with overrides."""
        d = config.drive
        kw: dict[str, Any] = dict(
            amplitude_v=d.amplitude_v, period_s=d.period_s, min_period_s=d.min_period_s,
            phase_offsets_rad=d.phase_offsets_rad, max_voltage_v=d.max_voltage_v,
            max_speed_radps=d.max_speed_radps, gains=d.closed_loop)
        kw.update(overrides)
        return cls(mode=mode, command=command, direction=direction, ramp_s=ramp_s,
                   encoder_timeout_s=encoder_timeout_s, **kw)


#: The DriveSettings fields the closed loop is built from (a change rebuilds it).
_CLOSED_LOOP_FIELDS = ('mode', 'command', 'amplitude_v', 'max_voltage_v', 'max_speed_radps',
                       'gains')


class MotorDrive:
    """A motor's drive electronics, ROS-free: what driver_node runs at every control tick.

    Open loop: eq (7) through an :class:`OpenLoopPhase`, so that a velocity command changes
    the stepping rate (its sign the phase order) and a position command steps to the
    nearest stage boundary; no command plays the paper's drive. Closed loop: a
    :class:`ClosedLoopDrive` started where the encoder first reads, 0 V while there is no
    reading or the last one is older than ``encoder_timeout_s``. Stalled
    (:class:`StallDetector`: no progress toward the target for ``stall_timeout_s`` while
    pushing): it holds where it stalled instead of pushing on, until a new command, new
    settings or a re-enable. Disabled: 0 V and the
    open-loop phase stops. ``state`` says which of these the last :meth:`voltages` did.
    """

    def __init__(self, config: MotorConfig, settings: DriveSettings):
        self.config = config
        self.settings = settings
        self.enabled = True
        self.state = 'starting'
        self.speed_command: float | None = None
        self.position_command: float | None = None
        self.encoder: tuple[float, float] | None = None   # (angle rad, speed rad/s)
        self.trajectory: Trajectory | None = None          # being followed
        self.tracking = TrackingStats()     # of the trajectory followed or last followed
        self.tracking_error_rad = math.nan  # reference - encoder at the last tick
        self._traj_t0 = 0.0
        self._phase = OpenLoopPhase(settings.period_s, config.stage_angle_rad)
        self._closed = self._build_closed()
        self._closed_ready = False
        self._open = self._build_open()
        self.stall = self._build_stall()
        # stalled: no progress found; it holds until a command, new settings or an enable
        self.stalled = False
        #: the target it was pushing toward when it stalled (it now holds where it is)
        self.stalled_target_rad: float | None = None
        self._apply_command()

    @property
    def n_phases(self) -> int:
        """Return the number of phase voltages."""
        return self.config.n_actuators

    def configure(self, settings: DriveSettings, config: MotorConfig | None = None) -> str:
        """Take new settings (and a new motor); return a warning or ''.

        A new period keeps the waveform point (no jump); a new motor restarts the phase;
        from the closed loop into the open loop the waveform continues from the stage the
        encoder reads (``OpenLoopPhase.align``).
        """
        old = self.settings
        self.settings = settings
        if (old.mode == 'closed_loop' and settings.mode == 'open_loop'
                and self.encoder is not None):
            # the open loop's waveform stood still meanwhile while the rotor went on:
            # continue it from the rotor's stage, not from where it was left
            self._phase.align(self.encoder[0], self._build_open().direction)
        new_motor = config is not None and config is not self.config
        if config is not None and new_motor:
            self.config = config
            self._phase = OpenLoopPhase(settings.period_s, self.config.stage_angle_rad)
        elif old.period_s != settings.period_s:
            self._phase = self._phase.with_period(settings.period_s)
        if new_motor or any(getattr(old, f) != getattr(settings, f)
                            for f in _CLOSED_LOOP_FIELDS):
            self._closed = self._build_closed()
            self._closed_ready = False      # restarts at the next encoder reading
        if new_motor or old.stall_timeout_s != settings.stall_timeout_s:
            self.stall = self._build_stall()
        return self._apply_command()

    def follow(self, trajectory: Trajectory, t_s: float) -> None:
        """Follow ``trajectory`` from drive time ``t_s`` (closed loop, position command).

        Raise :class:`TrajectoryError` in another mode. A new command or trajectory ends
        it; at its end the last point is held (it becomes the position command).
        """
        s = self.settings
        if s.mode != 'closed_loop' or s.command != 'position':
            raise TrajectoryError(f'a trajectory needs mode closed_loop and command position '
                                  f'(the drive is {s.mode}, {s.command})')
        self.trajectory = trajectory
        self._traj_t0 = float(t_s)
        self.tracking = TrackingStats()
        self.position_command = float(trajectory.positions_rad[-1])   # where it ends
        self.clear_stall()

    def set_velocity(self, speed_radps: float) -> str:
        """Take a velocity command (rad/s); return a warning or ''.

        The command in force sent again changes nothing (a publisher repeating its
        setpoint neither restarts the stall watch nor ends a stall).
        """
        v = float(speed_radps)
        if v == self.speed_command and self.trajectory is None:
            return ''
        self.trajectory = None
        self.speed_command = v
        return self._apply_command() if self.settings.command == 'velocity' else ''

    def set_position(self, angle_rad: float) -> str:
        """Take a position command (rad); return a warning or '' (a repeat changes nothing)."""
        a = float(angle_rad)
        if a == self.position_command and self.trajectory is None:
            return ''
        self.trajectory = None
        self.position_command = a
        return self._apply_command() if self.settings.command == 'position' else ''

    @property
    def target_rad(self) -> float:
        """Return the closed loop's position reference (rad)."""
        return self._closed.target_rad

    def clear_stall(self) -> None:
        """Drive again after a stall (a new command, a re-enable, new settings do it too)."""
        self.stalled = False
        self.stalled_target_rad = None
        self.stall.reset()

    def open_loop_angle(self) -> float:
        """Return the rotor angle the open-loop drive has stepped to (dead reckoning)."""
        return self._phase.open_loop_angle()

    def voltages(self, t_s: float, encoder_age_s: float | None = None) -> np.ndarray:
        """Return the phase voltages at drive time ``t_s``; ``state`` says why.

        ``encoder_age_s`` is how long ago ``encoder`` was read (the caller's clock).
        """
        s = self.settings
        if not self.enabled:
            self.state = 'disabled'
            self._phase.hold(t_s)
            self.stall.reset()             # (the watch runs only while the drive pushes)
            return np.zeros(self.n_phases)
        if s.mode == 'open_loop':
            t_eff = self._phase.advance(t_s)
            self.state = 'running'
            return np.asarray(self._open.voltages(t_eff), dtype=float)
        if self.encoder is None:
            self.state = 'waiting for encoder'
            self.stall.reset()
            return np.zeros(self.n_phases)
        if (s.encoder_timeout_s > 0.0 and encoder_age_s is not None
                and encoder_age_s > s.encoder_timeout_s):
            self.state = 'encoder timed out'
            self.stall.reset()
            return np.zeros(self.n_phases)
        if not self._closed_ready:     # start the commutation where the rotor is
            self._closed.reset(self.encoder[0])
            self._closed_ready = True
            self._apply_command()
        if self.stalled:               # holding where it stalled
            self.state = 'stalled'
            return np.asarray(self._closed.voltages(t_s, *self.encoder), dtype=float)
        self.state = 'running'
        traj = self.trajectory
        if traj is not None:
            ref, speed = traj.sample(t_s - self._traj_t0)
            self._closed.set_reference(ref, speed)
            self.tracking_error_rad = ref - self.encoder[0]
            self.tracking.add(self.tracking_error_rad)
            self.state = 'following trajectory'
            if t_s - self._traj_t0 >= traj.duration_s:       # done: hold the last point
                self.trajectory = None
                self.position_command = traj.positions_rad[-1]
                self._closed.set_position_target(self.position_command)
        u = np.asarray(self._closed.voltages(t_s, *self.encoder), dtype=float)
        if self.stall.update(t_s, self.encoder[0], self._closed.target_rad):
            # no pushing on against what holds the rotor: hold where it is (a release
            # would let a load turn it back)
            self.stalled = True
            self.stalled_target_rad = self._closed.target_rad
            self.trajectory = None
            self.state = 'stalled'
            self._closed.hold_at(self.encoder[0])
            return np.asarray(self._closed.voltages(t_s, *self.encoder), dtype=float)
        return u

    @property
    def saturated(self) -> bool:
        """Return whether the active law clipped its last voltages."""
        law = self._open if self.settings.mode == 'open_loop' else self._closed
        return bool(law.saturated)

    def _build_open(self) -> OpenLoopDrive:
        s = self.settings
        sign = -1 if (s.command == 'velocity' and self.speed_command is not None
                      and self.speed_command < 0) else 1
        return OpenLoopDrive.from_settings(s, sign)

    def _build_stall(self) -> StallDetector:
        # a quarter stage: a healthy push gains it in a fraction of a stage time
        return StallDetector(self.settings.stall_timeout_s, 0.25 * self.config.stage_angle_rad)

    def _build_closed(self) -> ClosedLoopDrive:
        s = self.settings
        return ClosedLoopDrive(self.config, s.command, amplitude_v=s.amplitude_v,
                               max_voltage_v=s.max_voltage_v, gains=s.gains,
                               max_speed_radps=s.max_speed_radps)

    def _apply_command(self) -> str:
        """Give the current command (or the paper's drive) to both laws."""
        s = self.settings
        self.clear_stall()
        self._open = self._build_open()    # the sign of a velocity is the phase order
        warning = ''
        phase = self._phase
        if s.command == 'velocity' and self.speed_command is not None:
            ts = phase.set_speed(self.speed_command, s.min_period_s)
            if (s.mode == 'open_loop' and math.isfinite(ts)
                    and ts <= s.min_period_s * (1 + 1e-12)):
                warning = (f'velocity_command {self.speed_command:g} rad/s limited to '
                           f'{2.0 * phase.stage_angle_rad / ts:.3g} rad/s by min_period '
                           f'{s.min_period_s:g} s (open loop)')
        elif s.command == 'position' and self.position_command is not None:
            phase.set_position(self.position_command, s.min_period_s, s.period_s)
        else:   # no command: the paper's drive
            phase.rate, phase.stop_at = 1.0, None
        if self._closed_ready:
            if s.command == 'velocity':
                self._closed.set_velocity_target(
                    self.speed_command if self.speed_command is not None
                    else 2.0 * self.config.stage_angle_rad / s.period_s)   # the paper's
            elif self.position_command is not None:
                self._closed.set_position_target(self.position_command)
            # position mode without a command: hold where the rotor was at reset
        return warning
