"""``ipmc-motor sweep SPEC.yaml`` (a design study on Dask) and ``sweep plot RESULTS``."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import CliError
from .common import pyplot, save_figure


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand."""
    p = sub.add_parser(
        'sweep', help='a design study over motor and drive parameters, on Dask',
        description='Run a study spec (YAML, see config/sweeps/ and docs/studies.md): every '
                    'point a motor run, measured, on a local Dask cluster or on --scheduler. '
                    '"ipmc-motor sweep plot RESULTS" draws a results table.')
    p.add_argument('target', metavar='SPEC', help='study spec YAML, or "plot"')
    p.add_argument('results', nargs='?', metavar='RESULTS',
                   help='with "plot": the results table (.parquet or .csv)')
    p.add_argument('--out', default=None, metavar='PATH',
                   help='results table (.parquet or .csv; default runs/<name>/results.parquet)'
                        '; with "plot": the figures directory (default: beside RESULTS)')
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='an existing Dask scheduler, e.g. tcp://host:8786 (default: a local '
                        'cluster on this machine\'s cores)')
    p.add_argument('--workers', type=int, default=None, metavar='N',
                   help='local cluster size (default: one per core)')
    p.add_argument('--resume', action='store_true',
                   help='continue the study in --out, skipping its finished points')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    p.add_argument('--cache-dir', default=None, metavar='DIR',
                   help='reduced-model cache (default: the mechanics config\'s)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute the subcommand; return the exit status."""
    from ..studies.spec import StudyError

    try:
        if args.target == 'plot':
            return _plot(args)
        return _study(args)
    except StudyError as exc:
        raise CliError(str(exc)) from None


def _study(args: argparse.Namespace) -> int:
    from ..studies.engine import run_study
    from ..studies.spec import load_spec

    if args.results is not None:
        raise CliError(f'unexpected argument {args.results!r} (a study takes one SPEC)')
    if args.workers is not None and (args.workers < 1 or args.scheduler):
        raise CliError('--workers: a positive count, for the local cluster only')
    spec = load_spec(args.target)
    out = Path(args.out) if args.out else Path('runs') / spec.name / 'results.parquet'
    result = run_study(spec, out, scheduler=args.scheduler, workers=args.workers,
                       resume=args.resume, progress=not args.no_progress,
                       cache_dir=args.cache_dir)
    print(f'{spec.name}: {result.points} points ({result.run} run on {result.workers} '
          f'workers, {result.skipped} already done), {result.failed} failed -> {result.out}')
    return 0


def _plot(args: argparse.Namespace) -> int:
    from ..studies.plot import figures
    from ..studies.results import read_frame

    if args.results is None:
        raise CliError('plot: give the results table (ipmc-motor sweep plot RESULTS)')
    frame = read_frame(args.results)
    outdir = Path(args.out) if args.out else Path(args.results).parent
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f'cannot create {outdir}: {exc.strerror}') from None
    plt = pyplot()
    figs = figures(frame, plt)
    for stem, fig in figs.items():
        path = outdir / f'{stem}.png'
        save_figure(fig, path)
        plt.close(fig)
        print(f'wrote {path}')
    failed = int(frame['failed'].astype(bool).sum())
    print(f'{len(frame)} points, {failed} failed')
    return 0
