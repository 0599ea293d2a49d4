"""``ipmc-motor identify DATA... --out FITTED.yaml``: fit the actuator model to measurements."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import CliError
from .common import pyplot, save_figure, writable_path


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``identify`` subcommand."""
    from ..model.identify import PARAMETERS
    p = sub.add_parser(
        'identify', help='fit the actuator parameters to measured voltage, current, curvature',
        description='Fit the IPMC actuator model (Ra + Rc, Y1-Y3, C-, kappa_e, Ye, Tm) to '
                    'measured time series, all files together, by weighted least squares. '
                    'DATA: CSV files in the `ipmc-motor actuator --csv` layout (time_s, '
                    'input_voltage_v, current_a, and curvature_1pm or tip_deflection_m '
                    'where measured) or bags with actuator_voltages, actuator_currents and '
                    'actuator_curvatures. Prints each parameter with its 95 %% interval, '
                    'what was held and why, the correlations and the errors; writes the '
                    'fitted actuator YAML (loadable wherever a model config is).',
        epilog='fittable: ' + ', '.join(PARAMETERS))
    p.add_argument('data', nargs='+', metavar='DATA', help='CSV files or bag directories')
    p.add_argument('--out', required=True, metavar='FITTED.yaml',
                   help='write the fitted actuator config here')
    p.add_argument('--start', default=None, metavar='ACTUATOR.yaml',
                   help='start values and strip geometry (default: the shipped Table 1)')
    p.add_argument('--sample', type=int, default=None, metavar='N',
                   help='the strip\'s sample (geometry) in the start file (default: its '
                        'default_sample)')
    p.add_argument('--free', default=None, metavar='A,B',
                   help='fit only these parameters (default: every one the data identify)')
    p.add_argument('--fix', action='append', default=[], metavar='NAME[=VALUE]',
                   help='hold a parameter at VALUE (SI units) or at its start value')
    p.add_argument('--actuator', type=int, action='append', default=None, metavar='K',
                   help='of a bag, fit actuator K (0-based; repeatable; default: all)')
    p.add_argument('--validate', nargs='+', default=[], metavar='DATA',
                   help='held-out data: report the fitted model\'s prediction error on it')
    p.add_argument('--plot', default=None, metavar='PNG',
                   help='write measured against fitted for every file')
    p.set_defaults(func=run)


def load(paths: list[str], actuators: list[int] | None) -> list:
    """Return the measurements of CSV files and bags; CliError naming a bad one."""
    from ..model.identify import DataError, load_csv
    from ..runs.series import actuator_measurements
    out = []
    for text in paths:
        p = Path(text)
        try:
            if p.is_dir() or p.suffix == '.mcap':
                out.extend(actuator_measurements(p, actuators))
            else:
                out.append(load_csv(p))
        except DataError as exc:
            raise CliError(str(exc)) from None
    return out


def _fixed(items: list[str]) -> tuple[dict[str, float], list[str]]:
    values, held = {}, []
    for item in items:
        name, eq, value = item.partition('=')
        if eq:
            try:
                values[name.strip()] = float(value)
            except ValueError:
                raise CliError(f'--fix {item}: {value!r} is not a number') from None
        else:
            held.append(name.strip())
    return values, held


def run(args: argparse.Namespace) -> int:
    """Execute the subcommand; return the exit status."""
    import yaml

    from ..model import actuator as act
    from ..model import identify as idf
    from ..model.errors import ConfigError, ModelError

    out = writable_path(args.out, 'fitted config')
    plot_path = writable_path(args.plot, 'plot') if args.plot else None
    try:
        start = act.load_actuator_params(args.start, sample=args.sample)
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    fixed, hold = _fixed(args.fix)
    free = None
    if args.free:
        free = [n.strip() for n in args.free.split(',') if n.strip()]
    for flag, names in (('--fix', hold + list(fixed)), ('--free', free or [])):
        unknown = [n for n in names if n not in idf.PARAMETERS]
        if unknown:
            raise CliError(f'{flag} {unknown[0]}: not a fittable parameter; fittable: '
                           f'{", ".join(idf.PARAMETERS)}')
    both = [n for n in hold + list(fixed) if n in (free or [])]
    if both:
        raise CliError(f'{both[0]} is in both --free and --fix: say one of them')
    if hold:       # (the default set: kappa_e stays held unless freed by name)
        base = free if free is not None else [n for n in idf.PARAMETERS
                                              if n not in idf.HELD_BY_DEFAULT]
        free = [n for n in base if n not in hold]
    data = load(args.data, args.actuator)
    held_data = load(args.validate, args.actuator) if args.validate else []
    try:
        result = idf.identify(data, start, free=free, fixed=fixed)
    except ModelError as exc:
        raise CliError(str(exc)) from None
    n_samples = sum(d.time_s.size for d in data)
    print(f'fitted {len(data)} series ({n_samples} samples) in {result.evaluations} model '
          f'runs, strip L = {start.geometry.length_m * 1e3:g} mm, W = '
          f'{start.geometry.width_m * 1e3:g} mm')
    for line in result.lines():
        print(line)
    for d in held_data:
        err = idf.prediction_error(result.params, d)
        print(f'held-out {d.name}: ' + ', '.join(f'rms {k} {v:.4g}' for k, v in err.items()))
    header = ['# IPMC actuator fitted by ipmc-motor identify to: '
              + ', '.join(d.name for d in data)]
    header += [f'# {line}' for line in result.lines()]
    mapping = idf.fitted_mapping(result, start.geometry)
    try:
        act.params_from_mapping(mapping)     # (what is written loads)
    except ConfigError as exc:
        raise CliError(f'the fitted parameters do not make an actuator: {exc}') from None
    text = '\n'.join(header) + '\n' + yaml.safe_dump(mapping, sort_keys=False)
    try:
        out.write_text(text)
    except OSError as exc:
        raise CliError(f'cannot write {out}: {exc.strerror or exc}') from None
    print(f'wrote {out}')
    if plot_path is not None:
        plot_fit(result.params, data + held_data, plot_path, len(data))
        print(f'wrote {plot_path}')
    return 0


def plot_fit(params, data: list, path: Path, n_fitted: int) -> None:
    """Plot measured against fitted current (and curvature or deflection) per series."""
    from ..model.identify import simulate
    plt = pyplot()
    rows = len(data)
    fig, axes = plt.subplots(rows, 2, figsize=(11, 2.6 * rows), squeeze=False)
    for r, d in enumerate(data):
        sim = simulate(params, d)
        kind = 'fitted' if r < n_fitted else 'held out'
        ax = axes[r][0]
        ax.plot(d.time_s, d.current_a * 1e3, '.', ms=1.5, color='0.6', label='measured')
        ax.plot(d.time_s, sim['current_a'] * 1e3, '-', lw=1.0, label='model')
        ax.set_ylabel('current [mA]')
        ax.set_title(f'{d.name} ({kind})', fontsize=9)
        ax.legend(fontsize=7)
        ax = axes[r][1]
        ch = d.mechanical
        if ch is None:
            ax.set_axis_off()
            continue
        scale, unit = (1.0, '1/m') if ch == 'curvature_1pm' else (1e3, 'mm')
        ax.plot(d.time_s, getattr(d, ch) * scale, '.', ms=1.5, color='0.6')
        ax.plot(d.time_s, sim[ch] * scale, '-', lw=1.0)
        ax.set_ylabel(f'{ch.split("_")[0]} [{unit}]')
    for ax in axes[-1]:
        ax.set_xlabel('time [s]')
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
