"""sim_node's settings: the simulated motor's run, its encoder, its views; ROS-free.

``physics_rate``, ``max_voltage`` and ``load_torque`` take their defaults from the motor
model (``model=``), the others from ``config/sim_node.yaml``. The per-actuator faults
(``fault.<actuator>.<leaf>``) are named by ``actuator_names``, so they are not fields
here: ``ros/fault_params.py`` makes their specs from the model's ``ActuatorFault``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from ..model import limits as lim
from ..model.drive import Encoder
from ..model.faults import ActuatorFault, EncoderFault, Faults
from ..model.scales import load_torque_limit_nm
from .schema import Settings, setting


def load_torque_check(load_torque_nm: float, config: Any) -> str:
    """Return why a load torque is beyond what the motor ``config`` holds, or ''."""
    limit = load_torque_limit_nm(config)
    if abs(load_torque_nm) > limit:
        return (f'load_torque {load_torque_nm:.4g} N m is beyond the {limit:.3g} N m all '
                f'strips of {config.name!r} together hold (its blocking torque)')
    return ''


@dataclass(frozen=True)
class ActuatorFaultSettings(Settings):
    """One actuator's fault parameters, ``fault.<actuator>.<param>`` of sim_node.

    Declared once per actuator (named by ``actuator_names``: ``ros/fault_params.py``
    makes ``fault.ipmc_2.open_circuit`` of the field ``open_circuit``); the Python names
    are those of :class:`..model.faults.ActuatorFault`, whose ``HEALTHY`` is the default.
    """

    NODE = 'sim_node'

    resistance_factor: float = setting(
        'resistance_factor', 'factor on the strip\'s electrode resistance Ra (cracked '
        'electrodes); 1 = as identified', '', *lim.RESISTANCE_FACTOR_RANGE)
    open_circuit: bool = setting(
        'open_circuit', 'no current reaches the strip (a broken lead); it keeps its charge '
        'but for the leakage')
    short_circuit: bool = setting(
        'short_circuit', 'the strip\'s electrodes bridged: it draws U / (factor Ra), the '
        'polymer discharges through Rc, it bends nothing')
    dehydration_rate_per_s: float = setting(
        'dehydration_rate', 'the strip dries: its bending fades as exp(-rate t) (less water '
        'carried by the cations); 0 = stops drying (a reset wets it again)', '1/s',
        *lim.DEHYDRATION_RATE_RANGE_PER_S)
    stuck: bool = setting(
        'stuck', 'the strip does not move: rigid where it is (caught against a tooth)')


@dataclass(frozen=True)
class SimSettings(Settings):
    """Every sim_node parameter but the per-actuator faults."""

    NODE = 'sim_node'

    model_config: str = setting(
        'model_config', 'motor model: a shipped name (paper_stepping, paper_literal) or a '
        'YAML path; a change at run time reloads the model (back to the initial state)')
    physics_rate_hz: float = setting(
        'physics_rate', 'physics step rate (simulated time); the model\'s time step range '
        'sets its range', 'Hz', *lim.PHYSICS_RATE_RANGE_HZ, model='physics_rate_hz')
    publish_rate_hz: float = setting(
        'publish_rate', 'state publish rate (simulated time); physics_rate must be an '
        'integer multiple of it', 'Hz', *lim.PUBLISH_RATE_RANGE_HZ)
    visualization_rate_hz: float = setting(
        'visualization_rate', 'MarkerArray rate (wall clock; 0 = off)', 'Hz',
        *lim.VIEW_RATE_RANGE_HZ)
    visualization_full_mesh: bool = setting(
        'visualization_full_mesh', 'markers with every surface triangle (3D view, ~25 ms per '
        'message) instead of the rotor top faces and the strips\' FEM mid-lines (~1 ms)')
    real_time_factor: float = setting(
        'real_time_factor', 'simulated s per wall s: 1 = wall clock, > 1 faster, 0 = as '
        'fast as possible (not 1: /clock is published)', '', *lim.REAL_TIME_FACTOR_RANGE)
    command_timeout_s: float = setting(
        'command_timeout', 'watchdog: no valid phase_voltages for this long (sim and wall '
        'time) -> 0 V and WARN; 0 = off', 's', *lim.TIMEOUT_RANGE_S)
    max_voltage_v: float = setting(
        'max_voltage', 'applied phase voltages are clamped to +-this (counted as '
        'saturation)', 'V', *lim.VOLTAGE_LIMIT_RANGE_V, model='drive.max_voltage_v')
    reject_voltage_v: float = setting(
        'reject_voltage', 'a command with any |U| above this is refused as out of range '
        '(>= max_voltage)', 'V', *lim.REJECT_VOLTAGE_RANGE_V)
    load_torque_nm: float = setting(
        'load_torque', 'external load torque on the rotor (changeable while running)', 'N m',
        *lim.LOAD_TORQUE_RANGE_NM, model='rotor_dynamics.load_torque_nm')
    encoder_counts_per_rev: int = setting('encoder_counts_per_rev', 'simulated encoder '
                                          'resolution', 'counts', *lim.ENCODER_COUNTS_RANGE)
    encoder_noise_counts: float = setting('encoder_noise', 'encoder noise (standard '
                                          'deviation)', 'counts',
                                          *lim.ENCODER_NOISE_RANGE_COUNTS)
    encoder_seed: int = setting('encoder_seed', 'seed of the encoder noise', '', *lim.SEED_RANGE)
    encoder_velocity_filter_s: float = setting(
        'encoder_velocity_filter', 'time constant of the encoder velocity estimate (0 = raw '
        'differences)', 's', *lim.ENCODER_FILTER_RANGE_S)
    actuator_names: tuple[str, ...] = setting(
        'actuator_names', 'actuator order of the per-actuator topics', read_only=True)
    frame_id: str = setting(
        'frame_id', 'frame of the visualization markers; \'\' = the URDF\'s root link, '
        '<joint_prefix>motor (under the launch file: robot_state_publisher\'s frame_prefix '
        'before it)', read_only=True)
    joint_prefix: str = setting(
        'joint_prefix', 'prefix of the joint name in joint_states and encoder (and of the '
        'links in robot_description): two motors in one robot description, as ipmc-motor '
        'urdf --prefix)', read_only=True)
    publish_robot_description: bool = setting(
        'publish_robot_description', 'publish the motor\'s URDF on robot_description '
        '(latched) for RViz and other model users (the poses come from '
        'robot_state_publisher\'s TF); off where that publishes it', read_only=True)
    start_paused: bool = setting('start_paused', 'start with the physics paused',
                                 read_only=True)
    wait_for_subscribers_s: float = setting(
        'wait_for_subscribers', 'hold the physics at t = 0 until one node subscribes to '
        'every state topic (a recorder: the bag then holds the run from its start), at most '
        'this long; 0 = off', 's', *lim.TIMEOUT_RANGE_S, read_only=True)
    live: bool = setting(
        'live', 'serve the live view: a Foxglove WebSocket server of the state channels, '
        'the 3D scene and these parameters (docs/live.md); imports foxglove only when true',
        read_only=True)
    live_host: str = setting('live_host', 'live view: the address to listen on (0.0.0.0 for '
                             'every interface)', read_only=True)
    live_port: int = setting('live_port', 'live view: the WebSocket port (0 = any free one, '
                             'logged)', '', *lim.PORT_RANGE, read_only=True)
    live_driver: str = setting(
        'live_driver', 'live view: the driver node whose amplitude, period and enable it '
        'changes (a name relative to this node\'s namespace; \'\' = none)', read_only=True)
    live_rate_hz: float = setting(
        'live_rate', 'live view: state messages per second at most (wall clock; each burst '
        'costs CPU, and a plot of this motor needs no more than 20)', 'Hz',
        *lim.LIVE_RATE_RANGE_HZ,
        read_only=True)
    live_scene_rate_hz: float = setting(
        'live_scene_rate', 'live view: 3D scene updates per second at most (wall clock; '
        'each with a state message, so at most live_rate)', 'Hz',
        *lim.LIVE_SCENE_RATE_RANGE_HZ, read_only=True)
    fault_encoder_dropout: bool = setting('fault.encoder_dropout',
                                          'fault: the encoder publishes nothing')
    fault_encoder_frozen: bool = setting(
        'fault.encoder_frozen', 'fault: the encoder repeats the count of the moment it froze '
        '(its speed estimate decays to 0)')
    fault_encoder_noise_counts: float = setting(
        'fault.encoder_noise', 'fault: extra encoder noise (standard deviation) on top of '
        'encoder_noise', 'counts', *lim.ENCODER_NOISE_RANGE_COUNTS)
    fault_command_delay_s: float = setting(
        'fault.command_delay', 'fault: each phase_voltages command takes effect this long '
        'after it arrives (simulated time)', 's', *lim.COMMAND_DELAY_RANGE_S)

    def cross_check(self) -> tuple[str, tuple[str, ...]]:
        """Return why physics_rate, publish_rate, reject_voltage, max_voltage clash, or ''."""
        ratio = self.physics_rate_hz / self.publish_rate_hz
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
            return (f'physics_rate ({self.physics_rate_hz} Hz) must be an integer multiple '
                    f'of publish_rate ({self.publish_rate_hz} Hz)',
                    ('physics_rate', 'publish_rate'))
        if self.reject_voltage_v < self.max_voltage_v:
            return (f'reject_voltage ({self.reject_voltage_v} V) must be >= max_voltage '
                    f'({self.max_voltage_v} V)', ('reject_voltage', 'max_voltage'))
        return '', ()

    @property
    def substeps(self) -> int:
        """Return the physics steps per publish tick."""
        return int(round(self.physics_rate_hz / self.publish_rate_hz))

    @property
    def encoder(self) -> tuple[int, float, int, float]:
        """Return what makes the encoder (a change: a new encoder, with a new history)."""
        return (self.encoder_counts_per_rev, self.encoder_noise_counts, self.encoder_seed,
                self.encoder_velocity_filter_s)

    def encoder_model(self) -> Encoder:
        """Return the encoder these settings simulate (without faults)."""
        return Encoder(counts_per_rev=self.encoder_counts_per_rev,
                       noise_counts=self.encoder_noise_counts, seed=self.encoder_seed,
                       velocity_filter_s=self.encoder_velocity_filter_s)

    def faults(self, actuators: Sequence[ActuatorFault]) -> Faults:
        """Return the faults these settings and the per-actuator ``actuators`` inject."""
        return Faults(tuple(actuators),
                      EncoderFault(dropout=self.fault_encoder_dropout,
                                   frozen=self.fault_encoder_frozen,
                                   extra_noise_counts=self.fault_encoder_noise_counts),
                      self.fault_command_delay_s)
