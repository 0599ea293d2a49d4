"""``ipmc-motor bag info BAG`` and ``ipmc-motor bag recover BAG [--out OUT]``."""

from __future__ import annotations

import argparse
import sys

from . import CliError


def _info(args: argparse.Namespace) -> int:
    from ..bag.errors import BagError
    from ..bag.info import bag_info, format_info

    try:
        info = bag_info(args.bag)
    except BagError as exc:
        raise CliError(str(exc)) from None
    print(format_info(info))
    if info['damage']:              # (exit 1: damaged, the rest described above)
        print(f'error: {args.bag}: damaged: {info["damage"][0]}; try: ipmc-motor bag recover '
              f'{args.bag}', file=sys.stderr)
        return 1
    return 0


def _recover(args: argparse.Namespace) -> int:
    from ..bag.errors import BagError
    from ..bag.recover import recover_bag

    try:
        report = recover_bag(args.bag, out=args.out)
    except BagError as exc:
        raise CliError(str(exc)) from None
    for line in report.lines():
        print(line)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``bag`` subcommand (``info``, ``recover``)."""
    parser = subparsers.add_parser('bag', help='inspect or recover a recorded bag (MCAP)',
                                   description='Inspect or recover a rosbag2 MCAP bag.')
    sub = parser.add_subparsers(dest='bag_command', metavar='ACTION')
    sub.required = True
    info = sub.add_parser('info', help='topics, types, counts, duration of a bag')
    info.add_argument('bag', help='bag directory (with metadata.yaml) or .mcap file')
    info.set_defaults(func=_info)
    recover = sub.add_parser(
        'recover', help='rewrite every complete chunk of a killed recording into a valid bag',
        description='Recover a bag whose writer was killed: every message of every complete '
                    'chunk is rewritten into a valid MCAP file and metadata.yaml is rebuilt. '
                    'In place (default) a damaged X.mcap is kept as X.mcap.truncated.')
    recover.add_argument('bag', help='bag directory or .mcap file')
    recover.add_argument('--out', help='write the recovered bag to this new directory instead')
    recover.set_defaults(func=_recover)
