"""The motor's own scales: the torque its strips can hold, the states no such motor reaches.

Where a parameter range or a plausibility check needs to know "how big is this motor",
it asks here, so that the numbers follow the model (its actuators, strips and rotor)
instead of being fixed for one motor.

* The blocking torque: every strip at the steady polymer voltage of ``voltage_v`` bends
  with the eq (3) moment M; held straight at its tip, a cantilever under a uniform moment
  M pushes with ``F = 3 M / (2 L)`` (the tip force whose deflection ``F L^3 / (3 E I)``
  cancels the moment's ``M L^2 / (2 E I)``). On the rotor's tooth tips, all strips
  together: ``T = N F r_tip``. A larger load overpowers every strip at once: the motor is
  simply driven backwards, so no load beyond it is a test of the motor.
* The plausible state: the rotor cannot turn faster than the largest torque on it (the
  strips' and the load) against its viscous friction allows, ``(T + |T_load|) / c``; a
  strip's tip cannot move farther than the strip is long; and every value is finite.
  ``PLAUSIBILITY_MARGIN`` times beyond is a numerical failure, not a motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .motor_config import MotorConfig
from .motor_state import MotorState

#: How far beyond the physical bounds a state must be to be called implausible.
PLAUSIBILITY_MARGIN = 10.0


def blocking_torque_nm(config: MotorConfig, voltage_v: float | None = None) -> float:
    """Return the torque all strips together hold at ``voltage_v``, at the tooth tips (N m).

    ``voltage_v`` defaults to the drive's voltage limit.
    """
    from .actuator import (  # (compiled: loaded on first use, not by a driver's import)
        bending_moment_nm,
        steady_polymer_voltage_v,
    )
    u = config.drive.max_voltage_v if voltage_v is None else float(voltage_v)
    p = config.actuator
    moment = abs(float(bending_moment_nm(steady_polymer_voltage_v(u, p), p)))
    force = 1.5 * moment / p.geometry.length_m
    return config.n_actuators * force * config.rotor.tooth_tip_radius_m


def load_torque_limit_nm(config: MotorConfig) -> float:
    """Return the largest |load torque| the motor takes: its blocking torque (N m)."""
    return blocking_torque_nm(config)


@dataclass(frozen=True)
class StateLimits:
    """Bounds past which a state is not a motion of this motor (SI units)."""

    max_speed_radps: float
    max_tip_deflection_m: float


def state_limits(config: MotorConfig, load_torque_nm: float,
                 voltage_v: float | None = None) -> StateLimits:
    """Return the plausibility bounds of ``config`` under ``load_torque_nm``."""
    torque = blocking_torque_nm(config, voltage_v) + abs(float(load_torque_nm))
    c = config.rotor_dynamics.viscous_friction_nms
    speed = torque / c if c > 0.0 else math.inf
    return StateLimits(max_speed_radps=PLAUSIBILITY_MARGIN * speed,
                       max_tip_deflection_m=PLAUSIBILITY_MARGIN
                       * config.actuator.geometry.length_m)


def implausible(state: MotorState, limits: StateLimits) -> str:
    """Return why ``state`` is no motion of the motor, or '' when it is plausible."""
    scalars = (state.rotor_angle_rad, state.rotor_speed_radps, state.rotor_torque_nm)
    if not (all(math.isfinite(x) for x in scalars) and np.all(np.isfinite(state[5]))):
        return 'the state is not finite'
    if abs(state.rotor_speed_radps) > limits.max_speed_radps:
        return (f'rotor speed {state.rotor_speed_radps:.4g} rad/s is beyond '
                f'{limits.max_speed_radps:.4g} rad/s ({PLAUSIBILITY_MARGIN:g} x what the '
                'strips and the load can drive against the friction)')
    tip = float(np.max(np.abs(state.tip_deflection_m))) if state[5].shape[1] else 0.0
    if tip > limits.max_tip_deflection_m:
        return (f'a strip tip moved {tip:.4g} m, beyond {limits.max_tip_deflection_m:.4g} m '
                f'({PLAUSIBILITY_MARGIN:g} x the strip length)')
    return ''


#: The span of simulated time over which ``BackDrive`` judges the rotor's rotation (s).
BACK_DRIVE_WINDOW_S = 10.0


class BackDrive:
    """How far the rotor turned the way its load torque pushes it, over a time window.

    The load range is the blocking torque, the most the strips hold still; a stepping
    drive loses its steps well below that (the pull-out torque), and the load then turns
    the rotor: a true motion, but the load's, not the drive's. A positive load torque
    opposes a positive rotation (it pushes the rotor towards negative angles). ``update``
    returns the rotation in the load's sense over the last ``window_s`` of model time; at
    one ``config.stage_angle_rad`` or more the load drives the motor (sim_node WARNs).
    """

    def __init__(self, window_s: float = BACK_DRIVE_WINDOW_S) -> None:
        from collections import deque
        self.window_s = float(window_s)
        self._samples: deque[tuple[float, float]] = deque()
        self._driven_at = -math.inf

    def reset(self) -> None:
        """Forget the history (a reset, a new model, a load change)."""
        self._samples.clear()
        self._driven_at = -math.inf

    def driven(self, t_s: float, angle_rad: float, load_torque_nm: float,
               stage_rad: float) -> tuple[float, bool]:
        """Add a sample; return (rotation with the load, back-driven).

        Back-driven from a window's rotation of ``stage_rad`` or more until a whole window
        has passed without one (a stick-slip rotor's slower windows do not flicker it).
        """
        turned = self.update(t_s, angle_rad, load_torque_nm)
        if turned >= stage_rad:
            self._driven_at = t_s
        return turned, t_s - self._driven_at < self.window_s

    def update(self, t_s: float, angle_rad: float, load_torque_nm: float) -> float:
        """Add a sample; return the rotation with the load over the window (rad, >= 0)."""
        s = self._samples
        if s and t_s < s[-1][0]:            # the time went back: a reset
            s.clear()
            self._driven_at = -math.inf
        s.append((float(t_s), float(angle_rad)))
        while len(s) > 2 and s[1][0] <= t_s - self.window_s:
            s.popleft()
        if load_torque_nm == 0.0:
            return 0.0
        return max(0.0, -math.copysign(1.0, load_torque_nm) * (s[-1][1] - s[0][1]))
