"""``ipmc-motor replay BAG [--rate R] [--loop] [--start S] [--topics ...] [--remap a:=b]``."""

from __future__ import annotations

import argparse

from . import CliError
from .common import float_in


def _replay(args: argparse.Namespace) -> int:
    from rclpy.exceptions import ParameterException

    from ..bag.errors import BagError
    from ..bag.reader import BagReader
    from ..model.errors import ModelError
    from ..settings.replay import ReplaySettings

    # only what was given: replay_node's shipped defaults and ranges decide the rest
    given = {'rate': args.rate, 'start_offset': args.start, 'topics': args.topics,
             'remap': args.remap, 'wait_for_matched': args.wait_for_matched,
             'loop': True if args.loop else None,
             'publish_clock': False if args.no_clock else None}
    params = {k: v for k, v in given.items() if v is not None}
    try:  # check the bag before starting ROS: a bad bag is one line, exit 2
        with BagReader(args.bag) as bag:
            duration = bag.duration_s
            if (args.start or 0.0) > duration:
                raise CliError(f'--start {args.start} s is past the end of the bag '
                               f'({duration:.3f} s)')
        ReplaySettings.from_params({**ReplaySettings.shipped_defaults(), **params,
                                    'bag': args.bag})      # (a bad remap: one line)
        from ..nodes.replay_node import replay
        count = replay(args.bag, **params)
    except (BagError, ModelError, ParameterException) as exc:
        raise CliError(str(exc)) from None
    print(f'published {count} messages from {args.bag}')
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``replay`` subcommand."""
    parser = subparsers.add_parser(
        'replay', help='publish a recorded bag with its original timing, QoS and /clock',
        description='Replay a rosbag2 MCAP bag (from the recorder, rosbag2 or rosbags) onto '
                    'the ROS graph. Set ROS_DOMAIN_ID as for the nodes.')
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--rate', type=float_in(), default=None,
                        help="speed factor (default: replay_node's rate)")
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--start', type=float_in(), default=None, metavar='S',
                        help='skip the first S seconds of the bag')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='replay only these recorded topics')
    parser.add_argument('--remap', nargs='+', metavar='FROM:=TO', default=None,
                        help='publish a recorded topic under another name')
    parser.add_argument('--no-clock', action='store_true',
                        help='do not generate /clock for a bag that has none')
    parser.add_argument('--wait-for-matched', type=float_in(), default=None, metavar='S',
                        help='wait up to S seconds for a subscriber on every topic first')
    parser.set_defaults(func=_replay)
