"""What the launch file passes each node, from its arguments (pure: tested without launch).

An argument left empty passes nothing, so the parameter files (the shipped ones or the
user's ``sim_params:=`` / ``driver_params:=``) decide; a given argument overrides them.
Whether the driver and the recorder follow ``/clock`` follows the sim's real-time factor,
from the argument or else from the sim's parameter file.
"""

from __future__ import annotations

from typing import Any, Mapping

from ..settings.files import read_parameter_file

#: With ``record:=true`` the sim holds t = 0 until the recorder subscribed, at most this long.
RECORDER_WAIT_S = 30.0


def sim_real_time_factor(rtf_arg: str, sim_params_file: str, namespace: str = '') -> float:
    """Return the sim's real-time factor: the argument, else its parameter file's value.

    The file's sections that apply to the sim in ``namespace`` (as rcl reads them).
    """
    if rtf_arg:
        try:
            return float(rtf_arg)
        except ValueError:
            raise ValueError(f'real_time_factor:={rtf_arg}: not a number') from None
    _, params = read_parameter_file('sim_node', sim_params_file, namespace)
    if 'real_time_factor' in params:
        return float(_checked('real_time_factor', params['real_time_factor']))
    return float(read_parameter_file('sim_node')[1]['real_time_factor'])   # shipped


def _sim_param(name: str, arg: str, sim_params_file: str, namespace: str,
               fallback: str) -> str:
    """Return a sim parameter: the launch argument, else the sim's file, else ``fallback``."""
    if arg:
        return arg
    _, params = read_parameter_file('sim_node', sim_params_file, namespace)
    return str(_checked(name, params[name])) if name in params else fallback


def _checked(name: str, value: Any) -> Any:
    """Return sim parameter ``name``'s ``value`` from a file, or ValueError naming why not."""
    from ..settings.schema import plain_value
    from ..settings.sim import SimSettings
    value = plain_value(value)
    reason = SimSettings.field_of(name).spec.check(value)
    if reason:
        raise ValueError(reason)
    return value


def sim_model_config(model_arg: str, sim_params_file: str, namespace: str = '') -> str:
    """Return the sim's motor model: the argument, else its parameter file's, else shipped."""
    return _sim_param('model_config', model_arg, sim_params_file, namespace,
                      str(read_parameter_file('sim_node')[1]['model_config']))


def sim_joint_prefix(prefix_arg: str, sim_params_file: str, namespace: str = '') -> str:
    """Return the sim's joint_prefix: the argument, else its parameter file's, else ''."""
    return _sim_param('joint_prefix', prefix_arg, sim_params_file, namespace, '')


def root_frame(namespace: str, joint_prefix: str) -> str:
    """Return the motor's root frame as robot_state_publisher names it: ``<ns>/<prefix>motor``."""
    ns = namespace.strip('/')
    return f'{ns}/{joint_prefix}motor' if ns else f'{joint_prefix}motor'


def state_publisher(args: Mapping[str, str], namespace: str,
                    installed: bool) -> dict[str, Any] | None:
    """Return robot_state_publisher's parameters, or None when it is not to start.

    ``args['robot_state_publisher']``: ``auto`` (start it when ``installed``), ``true``,
    ``false``. It gets the sim's model's URDF, ``frame_prefix`` ``<ns>/`` under a namespace
    and the sim's time base.
    """
    from ..model.motor_config import load_motor_config
    from .urdf import robot_description

    want = args.get('robot_state_publisher', 'auto') or 'auto'
    if want not in ('auto', 'true', 'false'):
        raise ValueError(f'robot_state_publisher:={want}: give auto, true or false')
    if want == 'false' or (want == 'auto' and not installed):
        return None
    model = sim_model_config(args.get('model_config', ''), args['sim_params'], namespace)
    rtf = sim_real_time_factor(args.get('real_time_factor', ''), args['sim_params'],
                               namespace)
    prefix = sim_joint_prefix(args.get('joint_prefix', ''), args['sim_params'], namespace)
    ns = namespace.strip('/')
    return {'robot_description': robot_description(load_motor_config(model), prefix=prefix),
            'frame_prefix': f'{ns}/' if ns else '', 'use_sim_time': rtf != 1.0}


def node_overrides(args: Mapping[str, str]) -> dict[str, dict[str, Any]]:
    """Return ``{node: {parameter: value}}`` for the launch arguments ``args``.

    ``args`` holds the launch arguments as strings: real_time_factor, model_config, mode,
    command, sim_params, output, namespace, record, joint_prefix ('' = not given), and
    ``state_publisher`` =
    ``started`` when robot_state_publisher runs beside the sim.
    """
    rtf = sim_real_time_factor(args.get('real_time_factor', ''), args['sim_params'],
                               args.get('namespace', ''))
    sim_time = rtf != 1.0
    sim: dict[str, Any] = {}
    driver: dict[str, Any] = {'use_sim_time': sim_time}
    recorder: dict[str, Any] = {'use_sim_time': sim_time}
    if args.get('real_time_factor'):
        sim['real_time_factor'] = rtf
    if args.get('model_config'):
        sim['model_config'] = driver['model_config'] = args['model_config']
    for name in ('mode', 'command'):
        if args.get(name):
            driver[name] = args[name]
    if args.get('output'):
        recorder['output'] = args['output']
    if args.get('record', '').lower() in ('true', '1', 'yes', 'on'):   # as launch reads it
        sim['wait_for_subscribers'] = RECORDER_WAIT_S
    # the sim starts when it has compiled (and, recording, when the recorder is there): the
    # drive's waveform starts with it, from its first encoder reading
    driver['wait_for_encoder'] = True
    ns = args.get('namespace', '').strip('/')
    if args.get('joint_prefix'):
        sim['joint_prefix'] = driver['joint_prefix'] = args['joint_prefix']
    if args.get('state_publisher') == 'started':
        # it publishes the description; the markers go on its prefixed root frame
        sim['publish_robot_description'] = False
        if ns:
            sim['frame_id'] = root_frame(ns, sim_joint_prefix(
                args.get('joint_prefix', ''), args['sim_params'], ns))
    return {'sim_node': sim, 'driver_node': driver, 'recorder_node': recorder}


def mount_transform(parent_frame: str, mount_pose: str, namespace: str,
                    joint_prefix: str = '') -> list[str] | None:
    """Return tf2_ros static_transform_publisher's arguments, or None without a parent.

    From ``parent_frame`` (a frame of the robot the motor is on) to the motor's root frame
    (``root_frame``: ``<ns>/<joint_prefix>motor``, as robot_state_publisher names it),
    at ``mount_pose`` "x y z roll pitch yaw" (m, rad).
    """
    if not parent_frame:
        return None
    try:
        pose = [float(x) for x in mount_pose.split()]
    except ValueError:
        pose = []
    if len(pose) != 6:
        raise ValueError(f'mount_pose:={mount_pose!r}: give six numbers, '
                         '"x y z roll pitch yaw" (m, rad)')
    out: list[str] = []
    for name, v in zip(('x', 'y', 'z', 'roll', 'pitch', 'yaw'), pose):
        out += [f'--{name}', repr(v)]
    return out + ['--frame-id', parent_frame, '--child-frame-id',
                  root_frame(namespace, joint_prefix)]


def executables(managed: str) -> dict[str, str]:
    """Return the executables of sim_node and driver_node: plain, or the lifecycle ones.

    ``managed`` as launch reads a boolean argument; the lifecycle nodes start unconfigured,
    for the stack that manages them (``ros2 lifecycle set``, a lifecycle manager).
    """
    on = managed.lower() in ('true', '1', 'yes', 'on')
    if not on and managed.lower() not in ('false', '0', 'no', 'off', ''):
        raise ValueError(f'managed:={managed}: give true or false')
    return {n: f'{n.split("_")[0]}_lifecycle_node' if on else n
            for n in ('sim_node', 'driver_node')}
