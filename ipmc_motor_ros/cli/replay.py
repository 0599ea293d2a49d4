"""``ipmc-motor replay BAG [--rate R] [--loop] [--start S] [--topics ...] [--remap a:=b]``."""

from __future__ import annotations

import argparse

from . import CliError
from .common import float_in


def _replay(args: argparse.Namespace) -> int:
    from ..bag.errors import BagError
    from ..bag.reader import BagReader

    try:  # check the bag before starting ROS: a bad bag is one line, exit 2
        with BagReader(args.bag) as bag:
            duration = bag.duration_s
            if args.start > duration:
                raise CliError(f'--start {args.start} s is past the end of the bag '
                               f'({duration:.3f} s)')
        from ..replay_node import parse_remaps, replay

        parse_remaps(args.remap or [])
        count = replay(args.bag, rate=args.rate, loop=args.loop, start=args.start,
                       topics=args.topics, remaps=args.remap, publish_clock=not args.no_clock,
                       wait_for_matched=args.wait_for_matched)
    except BagError as exc:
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
    parser.add_argument('--rate', type=float_in(1e-3, 1e3), default=1.0,
                        help='speed factor (default 1)')
    parser.add_argument('--loop', action='store_true', help='start over at the end')
    parser.add_argument('--start', type=float_in(0.0), default=0.0, metavar='S',
                        help='skip the first S seconds of the bag')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='replay only these recorded topics')
    parser.add_argument('--remap', nargs='+', metavar='FROM:=TO', default=[],
                        help='publish a recorded topic under another name')
    parser.add_argument('--no-clock', action='store_true',
                        help='do not generate /clock for a bag that has none')
    parser.add_argument('--wait-for-matched', type=float_in(0.0), default=0.0, metavar='S',
                        help='wait up to S seconds for a subscriber on every topic first')
    parser.set_defaults(func=_replay)
