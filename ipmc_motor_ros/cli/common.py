"""Small helpers shared by the ``ipmc-motor`` subcommands (CSV, plots, argument types)."""

from __future__ import annotations

import argparse
import csv
import math
import os
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from . import CliError


def float_in(low: float | None = None, high: float | None = None, *,
             low_open: bool = False) -> Callable[[str], float]:
    """Return an argparse type: a finite number in [low, high] (or (low, high])."""
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
        ok = math.isfinite(x) and (low is None or (x > low if low_open else x >= low)) and (
            high is None or x <= high)
        if not ok:
            if low is None and high is None:
                raise argparse.ArgumentTypeError(f'{text!r} must be finite')
            if low is not None and high is None:
                op = '>' if low_open else '>='
                raise argparse.ArgumentTypeError(f'{text!r} must be a finite number {op} {low:g}')
            lo = '-inf' if low is None else f'{low:g}'
            raise argparse.ArgumentTypeError(
                f'{text!r} is outside {"(" if low_open else "["}{lo}, {high:g}]')
        return x
    return parse


def int_in(low: int, high: int) -> Callable[[str], int]:
    """Return an argparse type: an integer in [low, high]."""
    def parse(text: str) -> int:
        try:
            x = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
        if not low <= x <= high:
            raise argparse.ArgumentTypeError(f'{text!r} is outside [{low}, {high}]')
        return x
    return parse


def setting_flags(parser: argparse.ArgumentParser, settings: Any, fields: Sequence[str],
                  notes: Mapping[str, str] | None = None) -> None:
    """Add a ``--<parameter>`` flag for each named field of a settings class.

    The node's parameter, as a flag: its name with dashes (``load_torque``:
    ``--load-torque``), the field's range checked (:func:`float_in`, :func:`int_in`), its
    doc and unit as the help (with ``notes[field]`` after it), the value in
    ``args.<field>`` (SI-named: ``args.load_torque_nm``), default None (the caller's: the
    motor config's, as the node's).
    """
    by_name = {f.name: f for f in settings.fields()}
    for name in fields:
        f = by_name[name]
        spec = f.spec
        kind: Callable[[str], Any] = (float_in(spec.low, spec.high) if f.kind == 'double'
                                      else int_in(int(spec.low), int(spec.high)))
        default = (f"the config's {spec.model_default}" if spec.model_default
                   else f'{settings.NODE}\'s')
        parser.add_argument(
            f'--{spec.name.replace("_", "-")}', dest=name, type=kind, default=None,
            metavar=spec.unit.replace(' ', '').upper() or 'X',
            help=f'{spec.description} [{spec.unit}] (default: {default})'
                 + (f'; {notes[name]}' if notes and name in notes else ''))


positive_float = float_in(0.0, low_open=True)
finite_float = float_in()


def writable_path(path: str | os.PathLike[str], what: str) -> Path:
    """Return ``path`` once its directory exists (created if needed) and is writable."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path('.')
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f'cannot create the directory for the {what} {p}: {exc}') from None
    if p.is_dir():
        raise CliError(f'the {what} path {p} is a directory')
    if not os.access(parent, os.W_OK):
        raise CliError(f'cannot write the {what} {p}: {parent} is not writable')
    return p


def write_csv(path: Path, header: Sequence[str], columns: Iterable[np.ndarray]) -> None:
    """Write equal-length columns to ``path`` with the given header row."""
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    try:
        with path.open('w', newline='', encoding='utf-8') as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(data.tolist())
    except OSError as exc:
        raise CliError(f'cannot write {path}: {exc}') from None


def save_figure(fig, path: Path) -> None:
    """Save a matplotlib figure as PNG, turning I/O failures into a CliError."""
    try:
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise CliError(f'cannot write {path}: {exc}') from None


def pyplot():
    """Import matplotlib.pyplot on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt
