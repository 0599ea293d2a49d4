"""``ipmc-motor plot BAG [--out DIR]``: Fig 11 style PNGs and the run summary of a bag."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import CliError


def _plot(args: argparse.Namespace) -> int:
    from ..bag.errors import BagError
    from ..bag.reader import BagReader
    from ..runs.analysis import load_run, summarize
    from ..runs.plot import plot_run

    bag = Path(args.bag)
    out = Path(args.out) if args.out else (bag if bag.is_dir() else bag.parent)
    try:
        with BagReader(bag) as reader:
            count = reader.message_count
        data = load_run(bag)
        summary = summarize(data, messages=count)
        paths = [] if args.no_figures else plot_run(data, out, title=bag.name)
    except BagError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f'cannot write figures to {out}: {exc.strerror or exc}') from None
    print(f'run summary of {bag} ({count} messages):')
    for line in summary.lines():
        print(f'  {line}')
    for path in paths:
        print(f'wrote {path}')
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plot`` subcommand."""
    parser = subparsers.add_parser(
        'plot', help='plot a recorded run (paper Fig 11 style) and print its summary',
        description='Write PNG figures (phase voltages; contact forces and currents; '
                    'curvatures; rotor angle against time) and print the run summary '
                    '(duration, steps, mean speed, peak/RMS currents, electrical energy).')
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--out', help='directory for the PNG files (default: the bag directory)')
    parser.add_argument('--no-figures', action='store_true', help='print the summary only')
    parser.set_defaults(func=_plot)
