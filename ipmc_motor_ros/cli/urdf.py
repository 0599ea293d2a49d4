"""``ipmc-motor urdf [--model M] [--prefix P] [--ros2-control [--plugin N]] [--out FILE]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import CliError


def _urdf(args: argparse.Namespace) -> int:
    from ..model.errors import ConfigError
    from ..model.motor_config import load_motor_config
    from ..ros.urdf import TOPIC_BASED_PLUGIN, robot_description, xacro_macro

    try:
        config = load_motor_config(args.model)
    except (ConfigError, OSError) as exc:
        raise CliError(str(exc)) from None
    if args.xacro:
        text = xacro_macro(config)
    else:
        text = robot_description(config, prefix=args.prefix, ros2_control=args.ros2_control,
                                 joint_commands_topic=args.joint_commands_topic,
                                 joint_states_topic=args.joint_states_topic,
                                 plugin=args.plugin or TOPIC_BASED_PLUGIN)
    if args.out:
        try:
            Path(args.out).write_text(text)
        except OSError as exc:
            raise CliError(f'--out {args.out}: {exc.strerror or exc}') from None
    else:
        sys.stdout.write(text)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``urdf`` subcommand."""
    p = subparsers.add_parser(
        'urdf', help='print the motor\'s URDF (its model\'s geometry, mass and inertia)',
        description='The robot description of a motor config: stator with the strips, '
                    'rotor on the continuous rotor_joint with the inertia the model '
                    'integrates; with --ros2-control, a <ros2_control> block for '
                    'topic_based_ros2_control.')
    p.add_argument('--model', default='paper_stepping', metavar='NAME',
                   help='shipped motor config name or YAML path (default: paper_stepping)')
    p.add_argument('--prefix', default='', metavar='PREFIX',
                   help='prefix of every link and joint name (two motors in one robot: '
                        'm1_, m2_; give sim_node and driver_node the same joint_prefix)')
    p.add_argument('--ros2-control', action='store_true',
                   help='add the <ros2_control> block (topic_based_ros2_control)')
    p.add_argument('--plugin', default=None, metavar='NAME',
                   help="the hardware plugin (default: topic_based_ros2_control's "
                        'TopicBasedSystem; README: its successor)')
    p.add_argument('--joint-commands-topic', default='joint_commands', metavar='TOPIC',
                   help="the bridge's command topic: driver_node's (default: joint_commands)")
    p.add_argument('--joint-states-topic', default='joint_states', metavar='TOPIC',
                   help="the bridge's state topic: sim_node's (default: joint_states)")
    p.add_argument('--xacro', action='store_true',
                   help='a xacro macro <xacro:ipmc_motor prefix parent *origin '
                        'ros2_control ...> instead (the shipped urdf/ipmc_motor.urdf.xacro)')
    p.add_argument('--out', default=None, metavar='FILE', help='write here, not to stdout')
    p.set_defaults(func=_urdf)
