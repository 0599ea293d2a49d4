"""``ipmc-motor demo``: the full motor as three ROS 2 processes, recorded, plotted."""

from __future__ import annotations

import argparse

from ..model import limits as lim
from . import CliError
from .common import float_in, positive_float


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    p = sub.add_parser(
        'demo', help='run sim_node + driver_node + recorder_node, then plot the bag',
        description='The main job: the paper\'s open-loop drive on the paper_stepping motor, '
                    'sim_node, driver_node and recorder_node as separate processes, faster '
                    'than real time; the MCAP bag goes under runs/, then it is plotted and '
                    'summarised.')
    p.add_argument('--duration', type=positive_float, default=50.0, metavar='S',
                   help='simulated seconds (default %(default)s)')
    top = lim.REAL_TIME_FACTOR_RANGE[1]   # sim_node's (its 0, as fast as it goes, no demo's)
    p.add_argument('--real-time-factor', type=float_in(0.0, top, low_open=True),
                   default=5.0, metavar='X',
                   help=f'simulation speed over wall time, (0, {top:g}] (default %(default)s; '
                        'the recorder drops nothing up to about 6 on 2 cores)')
    p.add_argument('--runs-dir', default='runs', metavar='DIR',
                   help='where the run directory is created (default %(default)s)')
    p.add_argument('--model-config', default='paper_stepping', metavar='NAME')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute the demo; exit status 1 if anything failed."""
    from ..model.errors import ConfigError
    from ..model.motor_config import load_motor_config
    from .demo_run import DemoError, report, run_demo

    try:
        period = load_motor_config(args.model_config).drive.period_s
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    try:
        bag = run_demo(args.duration, args.real_time_factor, args.runs_dir, args.model_config)
        report(bag, args.duration, period)
    except DemoError as exc:
        if 'cannot create the run directory' in str(exc):
            raise CliError(str(exc)) from None
        print(f'ipmc-motor demo: FAILED: {exc}')
        return 1
    print('ipmc-motor demo: OK')
    return 0
