"""``ipmc-motor replay BAG [--rate R] [--loop] [--start S] [--topics ...] [--remap a:=b]``."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from . import CliError
from .common import float_in

#: The executable the CLI runs: replay_node itself, as its own process (the CLI stays above
#: the library and never imports a node).
NODE_MODULE = 'ipmc_motor_ros.nodes.replay_node'


def run_replay_node(params: dict[str, Any]) -> int:
    """Run replay_node with ``params`` (a parameter file) to its end; return its status.

    Its output is the node's own (``[replay_node] published N messages``). SIGINT and
    SIGTERM sent to this process alone are passed on; a Ctrl-C reaches both (one process
    group) and the node ends as it does under ``ros2 run``.
    """
    import yaml

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / 'replay.yaml'
        path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}))
        proc = subprocess.Popen([sys.executable, '-m', NODE_MODULE,
                                 '--ros-args', '--params-file', str(path)],
                                env={**os.environ})
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def forward(signum: int, frame: Any) -> None:
            if proc.poll() is None:
                proc.send_signal(signum)

        for s in previous:
            signal.signal(s, forward)
        try:
            return proc.wait()
        finally:
            for s, h in previous.items():
                signal.signal(s, h)


def _replay(args: argparse.Namespace) -> int:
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
                                    'bag': args.bag})      # (a bad value: one line)
    except (BagError, ModelError) as exc:
        raise CliError(str(exc)) from None
    return run_replay_node({**params, 'bag': str(args.bag)})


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
