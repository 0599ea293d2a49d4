"""The motor's robot description (URDF), built from its motor config.

Built, not shipped as a file, so that every number in it is the model's: the rotor's mass
and inertia tensor integrated over its FEM mesh (``fem.rotor_mass_properties``), its hub
and teeth, the strips where the simulator clamps them (``motor.strip_mounts``). Links:

* ``motor``: the root, the frame of sim_node's markers (its ``frame_id``);
* ``stator`` (fixed to ``motor``): the strips as boxes at rest and their clamps;
* ``rotor`` on the continuous ``rotor_joint`` about +z, the joint sim_node publishes on
  ``joint_states``: the rotation since the start, 0 at t = 0; the joint's origin turns the
  rotor frame by the model's initial angle (rotor frame: tooth k at 2 pi k / n_teeth from
  +x), so tooth k stands at initial angle + joint + 2 pi k / n_teeth, as in the model.

``ros2_control=True`` adds a ``<ros2_control>`` block for ``topic_based_ros2_control``:
its TopicBasedSystem sends ``sensor_msgs/JointState`` commands (position or velocity of
``rotor_joint``) to driver_node's ``joint_commands`` topic and reads sim_node's
``joint_states`` (or the same with its successor, ``JOINT_STATE_TOPIC_PLUGIN``).
``prefix`` goes before every link and joint name, for a description of several motors:
sim_node and driver_node take the same ``joint_prefix`` and name their joint
``<prefix>rotor_joint``. No rclpy here: ``ipmc-motor urdf`` prints it, sim_node publishes it on
``robot_description``, the launch file gives it to robot_state_publisher.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from ..model.fem import rotor_mass_properties
from ..model.motor_config import MotorConfig, strip_mounts
from .conversions import ROTOR_JOINT

#: topic_based_ros2_control's hardware plugin, and its successor in ros-controls'
#: topic_based_hardware_interfaces (the same parameters and topics; newer Jazzy installs).
TOPIC_BASED_PLUGIN = 'topic_based_ros2_control/TopicBasedSystem'
JOINT_STATE_TOPIC_PLUGIN = 'joint_state_topic_hardware_interface/JointStateTopicSystem'

_COLORS = {'stator': (0.55, 0.55, 0.6, 1.0), 'strip': (0.85, 0.7, 0.2, 1.0),
           'rotor': (0.25, 0.45, 0.8, 1.0)}


def _num(x: float) -> str:
    return f'{x:.9g}'


def _vec(*xs: float) -> str:
    return ' '.join(_num(x) for x in xs)


def _visual(link: ET.Element, name: str, shape: ET.Element, xyz: tuple[float, ...],
            yaw: float, material: str) -> None:
    v = ET.SubElement(link, 'visual', name=name)
    ET.SubElement(v, 'origin', xyz=_vec(*xyz), rpy=_vec(0.0, 0.0, yaw))
    ET.SubElement(ET.SubElement(v, 'geometry'), shape.tag, shape.attrib)
    ET.SubElement(v, 'material', name=material)


def _box(*size: float) -> ET.Element:
    return ET.Element('box', size=_vec(*size))


def robot_description(config: MotorConfig, *, prefix: str = '', ros2_control: bool = False,
                      joint_commands_topic: str = 'joint_commands',
                      joint_states_topic: str = 'joint_states',
                      plugin: str = TOPIC_BASED_PLUGIN) -> str:
    """Return the URDF of ``config``'s motor as an XML string."""
    robot = ET.Element('robot', name=config.name)
    for name, rgba in _COLORS.items():
        ET.SubElement(ET.SubElement(robot, 'material', name=name), 'color', rgba=_vec(*rgba))
    ET.SubElement(robot, 'link', name=f'{prefix}motor')

    # the stator: strips at rest (length x thickness x width) and their clamps
    stator = ET.SubElement(robot, 'link', name=f'{prefix}stator')
    g = config.actuator.geometry
    clamps, axes = strip_mounts(config.stator)
    for k, ((cx, cy), (ex, ey)) in enumerate(zip(clamps, axes), start=1):
        yaw = math.atan2(ey, ex)
        half = 0.5 * g.length_m
        _visual(stator, f'strip_{k}', _box(g.length_m, g.thickness_m, g.width_m),
                (cx + half * ex, cy + half * ey, 0.0), yaw, 'strip')
        clamp = 2.0e-3
        _visual(stator, f'clamp_{k}', _box(clamp, 4.0 * g.thickness_m + clamp, g.width_m),
                (cx - 0.5 * clamp * ex, cy - 0.5 * clamp * ey, 0.0), yaw, 'stator')
    fixed = ET.SubElement(robot, 'joint', name=f'{prefix}stator_joint', type='fixed')
    ET.SubElement(fixed, 'parent', link=f'{prefix}motor')
    ET.SubElement(fixed, 'child', link=f'{prefix}stator')
    ET.SubElement(fixed, 'origin', xyz='0 0 0', rpy='0 0 0')

    # the rotor: hub and teeth, the model's mass and inertia
    r = config.rotor
    mass = rotor_mass_properties(r)
    rotor = ET.SubElement(robot, 'link', name=f'{prefix}rotor')
    inertial = ET.SubElement(rotor, 'inertial')
    ET.SubElement(inertial, 'origin', xyz='0 0 0', rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value=_num(mass.mass_kg))
    ixx, iyy = mass.transverse_inertia_kg_m2
    ET.SubElement(inertial, 'inertia', ixx=_num(ixx), ixy='0', ixz='0', iyy=_num(iyy),
                  iyz='0', izz=_num(mass.polar_inertia_kg_m2))
    _visual(rotor, 'hub', ET.Element('cylinder', radius=_num(r.outer_radius_m),
                                     length=_num(r.thickness_m)), (0.0, 0.0, 0.0), 0.0,
            'rotor')
    for k in range(int(r.n_teeth)):
        a = 2.0 * math.pi * k / r.n_teeth
        # from just inside the hub (so the box meets the round surface) to the tip
        inner = math.sqrt(max(r.outer_radius_m ** 2 - (0.5 * r.tooth_length_m) ** 2, 0.0))
        depth = r.tooth_tip_radius_m - inner
        mid = inner + 0.5 * depth
        _visual(rotor, f'tooth_{k + 1}', _box(depth, r.tooth_length_m, r.thickness_m),
                (mid * math.cos(a), mid * math.sin(a), 0.0), a, 'rotor')
    joint = ET.SubElement(robot, 'joint', name=f'{prefix}{ROTOR_JOINT}', type='continuous')
    ET.SubElement(joint, 'parent', link=f'{prefix}motor')
    ET.SubElement(joint, 'child', link=f'{prefix}rotor')
    # joint_states' rotor_joint is the rotation since the start (0 at t = 0); the model's
    # tooth 1 starts at rotor.initial_angle_deg: the joint's origin turns the rotor there
    ET.SubElement(joint, 'origin', xyz='0 0 0',
                  rpy=_vec(0.0, 0.0, config.rotor_dynamics.initial_angle_rad))
    ET.SubElement(joint, 'axis', xyz='0 0 1')
    ET.SubElement(joint, 'dynamics', damping=_num(config.rotor_dynamics.viscous_friction_nms),
                  friction=_num(config.rotor_dynamics.coulomb_friction_nm))
    if ros2_control:
        robot.append(ros2_control_block(prefix, joint_commands_topic, joint_states_topic,
                                        plugin))
    for m in robot.iter('material'):      # names of their own in a robot of many parts
        m.set('name', f'{prefix}ipmc_{m.get("name")}')
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding='unicode') + '\n'


#: The xacro macro's parameters and their defaults (the shipped file's interface).
XACRO_PARAMS = ("prefix:='' parent *origin ros2_control:=false "
                'joint_commands_topic:=joint_commands joint_states_topic:=joint_states '
                f'plugin:={TOPIC_BASED_PLUGIN}')


def xacro_macro(config: MotorConfig) -> str:
    """Return a xacro file defining ``<xacro:ipmc_motor>``: the motor, mounted on ``parent``.

    The links, joints and materials of :func:`robot_description` with the prefix, the
    optional ``<ros2_control>`` block and its topics as macro parameters, plus the fixed
    ``${prefix}mount_joint`` from ``parent`` to ``${prefix}motor`` at the ``origin``
    block. The shipped ``urdf/ipmc_motor.urdf.xacro`` is this for paper_stepping.
    """
    text = robot_description(config, prefix='${prefix}', ros2_control=True,
                             joint_commands_topic='${joint_commands_topic}',
                             joint_states_topic='${joint_states_topic}', plugin='${plugin}')
    parts = ET.fromstring(text)
    robot = ET.Element('robot', {'xmlns:xacro': 'http://www.ros.org/wiki/xacro'})
    robot.append(ET.Comment(
        f' The {config.name} motor of ipmc_motor_ros, made from its model (ipmc-motor '
        'urdf, its xacro option): include it and call '
        '<xacro:ipmc_motor prefix="m1_" parent="base_link"><origin xyz="0 0 0"/>'
        '</xacro:ipmc_motor>; ros2_control="true" adds the topic_based_ros2_control '
        'block. '))
    macro = ET.SubElement(robot, 'xacro:macro', name='ipmc_motor', params=XACRO_PARAMS)
    mount = ET.SubElement(macro, 'joint', name='${prefix}mount_joint', type='fixed')
    ET.SubElement(mount, 'parent', link='${parent}')
    ET.SubElement(mount, 'child', link='${prefix}motor')
    ET.SubElement(mount, 'xacro:insert_block', name='origin')
    for el in parts:
        if el.tag == 'ros2_control':
            ET.SubElement(macro, 'xacro:if', value='${ros2_control}').append(el)
        else:
            macro.append(el)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding='unicode') + '\n'


def ros2_control_block(prefix: str = '', joint_commands_topic: str = 'joint_commands',
                       joint_states_topic: str = 'joint_states',
                       plugin: str = TOPIC_BASED_PLUGIN) -> ET.Element:
    """Return the ``<ros2_control>`` element for topic_based_ros2_control (or ``plugin``).

    The bridge publishes a command only while the position command differs from the
    position state by more than ``trigger_joint_command_threshold`` (its default 1e-5),
    judged on the position interface even when a velocity controller writes: -1 sends every
    cycle, so velocity commands reach the drive. Its commands start at the state
    interfaces' ``initial_value``, 0: where joint_states starts (the joint is the rotation
    since the start), so that before a controller writes it commands where the rotor is.
    """
    block = ET.Element('ros2_control', name=f'{prefix}ipmc_motor', type='system')
    hw = ET.SubElement(block, 'hardware')
    ET.SubElement(hw, 'plugin').text = plugin
    for name, value in (('joint_commands_topic', joint_commands_topic),
                        ('joint_states_topic', joint_states_topic),
                        ('trigger_joint_command_threshold', '-1')):
        ET.SubElement(hw, 'param', name=name).text = value
    joint = ET.SubElement(block, 'joint', name=f'{prefix}{ROTOR_JOINT}')
    for iface in ('position', 'velocity'):
        ET.SubElement(joint, 'command_interface', name=iface)
    for iface, initial in (('position', 0.0), ('velocity', 0.0),
                           ('effort', None)):
        state = ET.SubElement(joint, 'state_interface', name=iface)
        if initial is not None:
            ET.SubElement(state, 'param', name='initial_value').text = _num(initial)
    return block
