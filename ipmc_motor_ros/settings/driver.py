"""driver_node's settings: the drive electronics, in SI units; ROS-free.

The fields whose default comes from the motor model (``model=``: the motor YAML's
``drive:`` section) describe the motor's drive; the others take theirs from
``config/driver_node.yaml``. :attr:`DriverSettings.drive` is what ``model.drive`` runs.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model import drive as dr
from ..model import limits as lim
from ..model.motor_config import ClosedLoopGains
from .schema import Settings, setting


def amplitude_check(amplitude_v: float, max_voltage_v: float) -> str:
    """Return why a drive amplitude does not fit under the output limit, or ''."""
    if amplitude_v > max_voltage_v:
        return f'amplitude ({amplitude_v} V) must be <= max_voltage ({max_voltage_v} V)'
    return ''


@dataclass(frozen=True)
class DriverSettings(Settings):
    """Every driver_node parameter (``ros2 param describe driver_node`` shows the same)."""

    NODE = 'driver_node'

    model_config: str = setting(
        'model_config', 'motor model the drive is for (shipped name or YAML path; must '
        'match the sim); its drive: section gives the defaults of the drive parameters')
    mode: str = setting('mode', 'open_loop: eq (7) waveform; closed_loop: encoder '
                        'commutation (needs the encoder topic)', choices=dr.MODES)
    command: str = setting('command', 'what velocity_command / position_command set',
                           choices=dr.COMMANDS)
    amplitude_v: float = setting('amplitude', 'drive amplitude U', 'V',
                                 *lim.AMPLITUDE_RANGE_V, model='drive.amplitude_v')
    period_s: float = setting('period', 'open-loop period Ts (two stages per period)', 's',
                              *lim.DRIVE_PERIOD_RANGE_S, model='drive.period_s')
    min_period_s: float = setting(
        'min_period', 'shortest period a velocity command may ask for (past the maximum '
        'step rate the motor loses steps)', 's', *lim.DRIVE_PERIOD_RANGE_S,
        model='drive.min_period_s')
    phase_offsets_rad: tuple[float, ...] = setting(
        'phase_offsets', 'eq (7) phase offsets phi_k, one per actuator', 'rad',
        elem_low=lim.PHASE_OFFSET_RANGE_RAD[0], elem_high=lim.PHASE_OFFSET_RANGE_RAD[1],
        model='drive.phase_offsets_rad')
    direction: int = setting('direction', 'phase order: +1 or -1', '',
                             *lim.PHASE_ORDER_RANGE, step=2)
    ramp_s: float = setting('ramp_time', 'amplitude ramp-in over the first seconds of the '
                            'drive (waveform time; a re-enable resumes at full amplitude)',
                            's', *lim.RAMP_RANGE_S)
    max_voltage_v: float = setting(
        'max_voltage', 'output limit: every phase voltage is clamped to +-max_voltage '
        '(counted as saturation)', 'V', *lim.VOLTAGE_LIMIT_RANGE_V,
        model='drive.max_voltage_v')
    output_deadband_v: float = setting(
        'output_deadband', 'phase voltages with |U| below this are published as 0 V (a '
        'driver stage that cannot put out small voltages; 0 = off)', 'V',
        *lim.VOLTAGE_LIMIT_RANGE_V)
    control_rate_hz: float = setting('control_rate', 'phase_voltages publish rate (ROS '
                                     'clock)', 'Hz', *lim.CONTROL_RATE_RANGE_HZ)
    max_speed_radps: float = setting(
        'max_speed', 'largest |velocity_command| accepted; the closed loop also clamps its '
        'speed reference to it', 'rad/s', *lim.SPEED_LIMIT_RANGE_RADPS,
        model='drive.max_speed_radps')
    kp_v_per_rad: float = setting(
        'kp', 'closed loop: proportional gain of the last-stage servo', 'V/rad',
        *lim.SERVO_GAIN_RANGE, model='drive.closed_loop.kp_v_per_rad')
    ki_v_per_rad_s: float = setting('ki', 'closed loop: integral gain', 'V/(rad s)',
                                    *lim.SERVO_GAIN_RANGE,
                                    model='drive.closed_loop.ki_v_per_rad_s')
    kd_v_per_radps: float = setting('kd', 'closed loop: derivative gain on the speed error',
                                    'V s/rad', *lim.SERVO_GAIN_RANGE,
                                    model='drive.closed_loop.kd_v_per_radps')
    advance_rad: float = setting('advance', 'closed loop: commutation advance angle', 'rad',
                                 *lim.COMMUTATION_ADVANCE_RANGE_RAD,
                                 model='drive.closed_loop.advance_rad')
    handoff_overlap_s: float = setting(
        'handoff_overlap', 'closed loop: previous pushers keep pushing this long after a '
        'stage switch', 's', *lim.HANDOFF_OVERLAP_RANGE_S,
        model='drive.closed_loop.handoff_overlap_s')
    max_position_rad: float = setting('max_position', 'largest |position_command| accepted',
                                      'rad', *lim.POSITION_COMMAND_RANGE_RAD)
    encoder_timeout_s: float = setting('encoder_timeout', 'closed loop: no encoder reading '
                                       'for this long -> 0 V and WARN (0 = off)', 's',
                                       *lim.TIMEOUT_RANGE_S)
    stall_timeout_s: float = setting(
        'stall_timeout', 'closed loop: the rotor gains less than a quarter stage toward its '
        'target for this long while pushing -> stalled: it holds where it is (no pushing '
        'on) and reports ERROR on /diagnostics until a new command, a parameter change or '
        '~/enable (0 = off)', 's', *lim.STALL_TIMEOUT_RANGE_S)
    start_enabled: bool = setting('start_enabled', 'publish the drive at start (false: 0 V '
                                  'until ~/enable true)', read_only=True)
    joint_prefix: str = setting('joint_prefix', 'prefix of the joint name the encoder, '
                                'joint_commands and joint_trajectory name: the sim\'s '
                                'joint_prefix', read_only=True)
    wait_for_encoder: bool = setting(
        'wait_for_encoder', 'publish nothing and hold the drive\'s time at 0 until the '
        'first encoder reading: the drive starts with the motor (a sim held at t = 0 for a '
        'recorder, or paused)', read_only=True)

    def cross_check(self) -> tuple[str, tuple[str, ...]]:
        """Return why the amplitude is over the output limit, or ''."""
        why = amplitude_check(self.amplitude_v, self.max_voltage_v)
        return (why, ('amplitude', 'max_voltage')) if why else ('', ())

    @property
    def gains(self) -> ClosedLoopGains:
        """Return the closed loop's gains."""
        return ClosedLoopGains(kp_v_per_rad=self.kp_v_per_rad,
                               ki_v_per_rad_s=self.ki_v_per_rad_s,
                               kd_v_per_radps=self.kd_v_per_radps,
                               advance_rad=self.advance_rad,
                               handoff_overlap_s=self.handoff_overlap_s)

    @property
    def drive(self) -> dr.DriveSettings:
        """Return what ``model.drive.MotorDrive`` runs."""
        return dr.DriveSettings(
            mode=self.mode, command=self.command, amplitude_v=self.amplitude_v,
            period_s=self.period_s, min_period_s=self.min_period_s,
            phase_offsets_rad=self.phase_offsets_rad, direction=self.direction,
            ramp_s=self.ramp_s, max_voltage_v=self.max_voltage_v,
            max_speed_radps=self.max_speed_radps, gains=self.gains,
            encoder_timeout_s=self.encoder_timeout_s, stall_timeout_s=self.stall_timeout_s)
