"""The ``ipmc-motor`` command line: one subcommand per module in this package.

Each module listed in ``_COMMANDS`` exposes ``register(subparsers)``, which adds its
subcommand and sets ``func`` (taking the parsed namespace, returning an exit status).
Bad arguments exit with status 2 and one message, as argparse does.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import Sequence

# Subcommand modules, in the order --help lists them.
_COMMANDS = (
    'actuator', 'identify', 'motor', 'sweep', 'demo', 'bag', 'replay', 'plot', 'urdf',
)


class CliError(Exception):
    """A user error found after parsing (bad path, bad value): message and exit 2."""


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog='ipmc-motor',
        description='Simulated IPMC rotary motor: actuator and motor runs, bags, plots.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND')
    sub.required = True
    for name in _COMMANDS:
        module = importlib.import_module(f'{__name__}.{name}')
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ipmc-motor`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f'ipmc-motor {args.command}: error: {exc}', file=sys.stderr)
        return 2
    except BrokenPipeError:              # `ipmc-motor bag info | head`: the reader left
        try:
            sys.stdout = open(os.devnull, 'w')     # (no second error flushing at exit)
        except OSError:
            pass
        return 0
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
