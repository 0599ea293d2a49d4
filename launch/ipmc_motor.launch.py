"""Launch the simulated IPMC motor: sim_node + driver_node (+ recorder_node with record:=true).

    ros2 launch ipmc_motor_ros ipmc_motor.launch.py
    ros2 launch ipmc_motor_ros ipmc_motor.launch.py real_time_factor:=5.0 record:=true
    ros2 launch ipmc_motor_ros ipmc_motor.launch.py mode:=closed_loop command:=position

Both nodes read the package's shipped config/sim_node.yaml and config/driver_node.yaml
(also passed here as --params-file, so a copy can be edited and given with
sim_params:=/path/file.yaml / driver_params:=...). The arguments real_time_factor,
model_config, mode and command override those files only when given. With a real-time
factor other than 1.0 (argument or file) the sim publishes /clock and the driver (and
recorder) get use_sim_time:=true. Where robot_state_publisher is installed it starts too
(robot_state_publisher:=auto) with the model's URDF (frame_prefix <namespace>/), and
publishes robot_description in the sim's stead; parent_frame:=base_link (mount_pose:="x y z
roll pitch yaw") mounts the motor's root frame on a frame of your robot. With record:=true
the sim holds t = 0 until the recorder has subscribed to its state topics
(wait_for_subscribers), so the bag holds
the run from its start; the driver's waveform starts with the motor, at its first encoder
reading (wait_for_encoder).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription

PACKAGE = 'ipmc_motor_ros'


def _nodes(context, *args, **kwargs):
    """Build the node actions once the launch arguments are known."""
    from ament_index_python.packages import get_packages_with_prefixes

    from ipmc_motor_ros.ros.launch_args import (
        executables,
        mount_transform,
        node_overrides,
        sim_joint_prefix,
        state_publisher,
    )

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    ns = arg('namespace')
    given = {name: arg(name) for name in (
        'real_time_factor', 'model_config', 'mode', 'command', 'sim_params', 'output',
        'robot_state_publisher', 'record', 'joint_prefix')}
    rsp = state_publisher(given, ns, 'robot_state_publisher' in get_packages_with_prefixes())
    over = node_overrides({**given, 'namespace': ns,
                           'state_publisher': 'started' if rsp else ''})
    sim_params = [arg('sim_params'), over['sim_node']]
    driver_params = [arg('driver_params'), over['driver_node']]
    recorder_params = [over['recorder_node']]
    extra = [] if rsp is None else [
        Node(package='robot_state_publisher', executable='robot_state_publisher',
             name='robot_state_publisher', namespace=ns, parameters=[rsp], output='screen')]
    exe = executables(arg('managed'))
    mount = mount_transform(arg('parent_frame'), arg('mount_pose'), ns,
                            sim_joint_prefix(given['joint_prefix'], given['sim_params'], ns))
    if mount is not None:     # the motor on a frame of the robot (one TF tree)
        extra.append(Node(package='tf2_ros', executable='static_transform_publisher',
                          name='motor_mount', namespace=ns, arguments=mount, output='screen'))
    return extra + [
        Node(package=PACKAGE, executable=exe['sim_node'], name='sim_node', namespace=ns,
             parameters=sim_params, output='screen', emulate_tty=True),
        Node(package=PACKAGE, executable=exe['driver_node'], name='driver_node', namespace=ns,
             parameters=driver_params, output='screen', emulate_tty=True),
        Node(package=PACKAGE, executable='recorder_node', name='recorder_node',
             namespace=ns, parameters=recorder_params, output='screen', emulate_tty=True,
             condition=IfCondition(LaunchConfiguration('record'))),
    ]


#: The launch arguments: name, default ('' leaves the parameter files in charge), meaning.
ARGUMENTS = (
    ('real_time_factor', '', '1.0 wall clock, > 1 faster, 0 as fast as possible'),
    ('model_config', '', 'paper_stepping, paper_literal or a motor YAML'),
    ('mode', '', 'driver mode: open_loop or closed_loop'),
    ('command', '', 'driver command: velocity or position'),
    ('namespace', '', 'namespace of all nodes (topics are relative)'),
    ('sim_params', '<config>/sim_node.yaml', 'sim_node parameter file'),
    ('driver_params', '<config>/driver_node.yaml', 'driver_node parameter file'),
    ('record', 'false', 'true: also start recorder_node (MCAP bag)'),
    ('robot_state_publisher', 'auto',
     "auto: start it with the motor's URDF when it is installed; true; false"),
    ('joint_prefix', '', 'm1_: the joint m1_rotor_joint, the links m1_... (two motors in one '
     'robot description)'),
    ('managed', 'false', 'true: the lifecycle nodes, unconfigured, for your lifecycle manager'),
    ('parent_frame', '', "a frame of your robot: the motor's root frame is mounted on it "
     '(tf2_ros static transform)'),
    ('mount_pose', '0 0 0 0 0 0', 'the motor on parent_frame: x y z roll pitch yaw (m, rad)'),
    ('output', '', "recorder bag directory ('' = runs/<timestamp>)"),
)


def generate_launch_description():
    """Return the launch description (arguments, then the nodes)."""
    cfg = os.path.join(get_package_share_directory(PACKAGE), 'config')
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default.replace('<config>', cfg),
                                description=text) for name, default, text in ARGUMENTS),
        OpaqueFunction(function=_nodes),
    ])
