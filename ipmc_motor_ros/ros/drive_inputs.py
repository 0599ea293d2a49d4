"""driver_node's inputs and output, checked: commands, trajectories, encoder, phase voltages.

:class:`DriveInputs` takes each input message of driver_node (``conversions.py`` checks
its shape, joint and range; a refused one is counted and the last good command stays)
and hands it to the ``model.drive.MotorDrive``. :func:`shape_output` makes one control
tick's phase voltages safe to publish; :func:`judge_change` judges a run-time parameter
change. Each returns ``(level, line)`` pairs or reasons for the node to log; no graph, so
they are tested without one (test/ros/test_drive_inputs.py).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from std_msgs.msg import Float64

from ..model.trajectory import TrajectoryError
from ..model.trajectory import check as check_trajectory
from . import conversions as conv
from .drive_report import DriveCounters, trajectory_start_delay
from .params import settings_change, try_config

#: (level, line): what to log ('' : nothing; 'refused': an input refused).
Said = tuple[str, str]
NOTHING: Said = ('', '')


class DriveInputs:
    """The checked inputs of one driver node's drive."""

    def __init__(self, drive: Any, count: DriveCounters, joint: str) -> None:
        self.drive, self.count, self.joint = drive, count, joint
        self.last_joint_command: tuple[str, float] | None = None
        self.encoder_wall_s: float | None = None

    def _refuse(self, chk: Any, topic: str) -> Said:
        self.count.reject(chk.kind, chk.reason)
        return 'refused', f'{topic} refused, keeping the last good command: {chk.reason}'

    @staticmethod
    def warned(warning: str) -> Said:
        """Return a drive's warning (or '') as what to log."""
        return ('warn', warning) if warning else NOTHING

    def _target(self, command: str, s: Any) -> tuple[float, Any]:
        """Return the range limit and the drive's setter of a ``command`` value."""
        if command == 'position':
            return s.max_position_rad, self.drive.set_position
        return s.max_speed_radps, self.drive.set_velocity

    def _scalar(self, msg: Any, s: Any, command: str) -> Said:
        topic = f'{command}_command'
        limit, set_target = self._target(command, s)
        chk = conv.scalar_from_msg(msg, topic, -limit, limit)
        if not chk.ok:
            return self._refuse(chk, topic)
        return self.warned(set_target(chk.value))

    def velocity(self, msg: Any, s: Any) -> Said:
        """Take a velocity_command (rad/s)."""
        return self._scalar(msg, s, 'velocity')

    def position(self, msg: Any, s: Any) -> Said:
        """Take a position_command (rad)."""
        return self._scalar(msg, s, 'position')

    def joint_command(self, msg: Any, s: Any) -> Said:
        """Take a joint_commands JointState: position or velocity, as ``command`` says."""
        command = s.command
        chk = conv.joint_command_from_msg(msg, command, self.joint)
        limit, set_target = self._target(command, s)
        if chk.ok:
            chk = conv.scalar_from_msg(Float64(data=chk.value), f'joint_commands {command}',
                                       -limit, limit)
        if not chk.ok:
            return self._refuse(chk, 'joint_commands')
        # a bridge repeats its command every control cycle: only a new value is a new
        # command (so that an idle bridge does not cancel a trajectory sent meanwhile)
        if self.last_joint_command == (command, chk.value):
            return NOTHING
        self.last_joint_command = (command, chk.value)
        return self.warned(set_target(chk.value))

    def trajectory(self, msg: Any, s: Any, *, active: bool, now_s: float,
                   drive_time_s: float) -> list[Said]:
        """Take a joint_trajectory; ``now_s``: ROS time, ``drive_time_s``: the drive's."""
        chk = conv.trajectory_from_msg(msg, self.joint)
        said: list[Said] = []
        if chk.ok and not active:
            chk = conv.Checked(reason='the driver is inactive (a managed node: activate it '
                               'first)', kind='trajectory')
        if chk.ok and self.drive.encoder is None:
            chk = conv.Checked(reason='no encoder reading yet (the trajectory starts '
                               'where the rotor is)', kind='trajectory')
        if chk.ok:
            try:
                traj = check_trajectory(*chk.value, start_rad=self.drive.encoder[0],
                                        max_speed_radps=s.max_speed_radps)
                delay, note = trajectory_start_delay(conv.time_to_s(msg.header.stamp), now_s)
                if note:
                    said.append(('info', note))
                self.drive.follow(traj, drive_time_s + delay)
            except TrajectoryError as exc:
                chk = conv.Checked(reason=str(exc), kind='trajectory')
        if not chk.ok:
            return [self._refuse(chk, 'joint_trajectory')]
        return [*said, ('info', f'following a trajectory of {len(traj.times_s)} points, '
                                f'{traj.duration_s:g} s, to {traj.positions_rad[-1]:.4g} rad')]

    def encoder(self, msg: Any, wall_s: float) -> Said:
        """Take an encoder JointState (the closed loop's feedback)."""
        chk = conv.encoder_from_msg(msg, self.joint)
        if not chk.ok:
            return self._refuse(chk, 'encoder')
        self.drive.encoder = chk.value
        self.encoder_wall_s = wall_s
        return NOTHING


def shape_output(u: Any, n: int, s: Any, count: DriveCounters, law_saturated: bool,
                 ) -> tuple[np.ndarray, str]:
    """Return the phase voltages to publish of a tick's drive law output ``u``.

    Anything but ``n`` finite values is 0 V (and the error line); |U| below
    ``output_deadband`` is 0 V. Counts the tick and whether the law clipped it (the drive
    law clips to max_voltage: the one place).
    """
    line = ''
    if u.shape != (n,) or not np.all(np.isfinite(u)):
        line = f'drive law gave {u!r}; publishing 0 V'
        u = np.zeros(n)
    count.saturated = law_saturated
    if s.output_deadband_v > 0.0:
        u = np.where(np.abs(u) < s.output_deadband_v, 0.0, u)
    count.saturated_ticks += int(count.saturated)
    count.ticks += 1
    return u, line


def judge_change(settings: Any, params: Sequence[Any], n: int) -> tuple[Any, Any, str]:
    """Judge rclpy ``params`` against driver ``settings`` driving ``n`` phases.

    Return ``(new settings, new model config or None, '')`` or ``(None, None, reason)``.
    """
    new, reason = settings_change(settings, params)
    if new is None:
        return None, None, reason
    cfg = None
    if new.model_config != settings.model_config:
        cfg = try_config(new.model_config)
        if isinstance(cfg, str):
            return None, None, cfg
        if cfg.n_actuators != n:
            return None, None, (f'model_config {new.model_config!r} has {cfg.n_actuators} '
                                f'actuators, the node drives {n}')
    if len(new.phase_offsets_rad) != n:
        return None, None, f'phase_offsets: {len(new.phase_offsets_rad)} values, expected {n}'
    return new, cfg, ''
