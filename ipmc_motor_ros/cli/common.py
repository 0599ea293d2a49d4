"""Small helpers shared by the ``ipmc-motor`` subcommands (CSV, plots, argument types)."""

from __future__ import annotations

import argparse
import csv
import math
import os
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from . import CliError


def positive_float(text: str) -> float:
    """Argparse type: a finite number > 0."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not (math.isfinite(x) and x > 0.0):
        raise argparse.ArgumentTypeError(f'{text!r} must be a finite number > 0')
    return x


def finite_float(text: str) -> float:
    """Argparse type: any finite number."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number') from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f'{text!r} must be finite')
    return x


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
