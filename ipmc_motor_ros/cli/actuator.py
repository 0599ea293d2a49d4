"""``ipmc-motor actuator``: run one IPMC actuator on a step, square or sine input."""

from __future__ import annotations

import argparse

import numpy as np

from ..model import actuator as act
from ..model.errors import ConfigError, ModelError
from ..model.limits import TIME_STEP_RANGE_S
from ..model.motor import load_motor_config
from ..model.waveforms import WAVEFORMS, sample_waveform
from . import CliError
from .common import float_in, positive_float, pyplot, save_figure, writable_path, write_csv

CSV_COLUMNS = ('time_s', 'input_voltage_v', 'polymer_voltage_v', 'current_a',
               'curvature_1pm', 'tip_deflection_m')


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``actuator`` subcommand."""
    p = sub.add_parser(
        'actuator', help='run one IPMC actuator (paper eqs 1-6, 8)',
        description='Simulate one IPMC actuator (sample of Table 2) on a step, square or '
                    'sine input voltage; print a summary, optionally write CSV and PNG.')
    p.add_argument('--waveform', choices=WAVEFORMS, default='square')
    p.add_argument('--amplitude', type=float_in(-10.0, 10.0), default=1.25, metavar='V',
                   help='input amplitude in volts, [-10, 10] (default 1.25; a negative value '
                        'with an exponent needs the --amplitude=-1e-1 form)')
    p.add_argument('--period', type=positive_float, default=15.0, metavar='S',
                   help='period in seconds for square and sine (default 15)')
    p.add_argument('--duration', type=float_in(0.0, 3600.0, low_open=True), default=30.0,
                   metavar='S', help='simulated time in seconds, (0, 3600] (default 30)')
    p.add_argument('--time-step', type=float_in(*TIME_STEP_RANGE_S), default=None,
                   metavar='S', help='fixed integration step in seconds (default: the '
                                     'paper_stepping motor\'s physics.time_step_s)')
    p.add_argument('--sample', type=int, default=None, metavar='N',
                   help='IPMC sample of Table 2 (default: the config default, 1)')
    p.add_argument('--config', default=None, metavar='FILE',
                   help='actuator YAML (default: the shipped config/models/actuator.yaml)')
    p.add_argument('--csv', default=None, metavar='PATH', help='write the trace as CSV')
    p.add_argument('--plot', default=None, metavar='PATH', help='write a PNG plot')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute the subcommand; return the exit status."""
    try:
        params = act.load_actuator_params(args.config, sample=args.sample)
    except ConfigError as exc:
        raise CliError(str(exc)) from None
    csv_path = writable_path(args.csv, 'CSV file') if args.csv else None
    plot_path = writable_path(args.plot, 'plot') if args.plot else None
    dt = args.time_step if args.time_step is not None else \
        load_motor_config('paper_stepping').time_step_s
    n = int(round(args.duration / dt))
    if n < 1:
        raise CliError(f'--duration {args.duration} is shorter than one step ({dt} s)')
    u = sample_waveform(args.waveform, args.amplitude, args.period, n, dt)
    sim = act.ActuatorSimulator(params, 1)
    try:
        tr = {k: (v[:, 0] if v.ndim == 2 else v) for k, v in sim.run(u, dt).items()}
    except ModelError as exc:
        raise CliError(str(exc)) from None
    print_summary(args, params, tr)
    if csv_path is not None:
        write_csv(csv_path, CSV_COLUMNS, [tr[c] for c in CSV_COLUMNS])
        print(f'wrote {csv_path}')
    if plot_path is not None:
        plot_trace(tr, plot_path, f'IPMC sample {params.sample_id}, '
                                  f'{args.waveform} {args.amplitude:g} V')
        print(f'wrote {plot_path}')
    return 0


def print_summary(args: argparse.Namespace, params: act.ActuatorParams,
                  tr: dict[str, np.ndarray]) -> None:
    """Print the run's key figures as a small table."""
    i = tr['current_a']
    k_peak = float(np.max(np.abs(tr['curvature_1pm'])))
    v_ss = act.steady_polymer_voltage_v(abs(args.amplitude), params)
    rows = [
        ('sample', f'{params.sample_id} (L = {params.geometry.length_m * 1e3:g} mm, '
                   f'W = {params.geometry.width_m * 1e3:g} mm)'),
        ('input', f'{args.waveform}, {args.amplitude:g} V, period {args.period:g} s, '
                  f'{args.duration:g} s'),
        ('peak |current|', f'{np.max(np.abs(i)) * 1e3:.3f} mA'),
        ('final current', f'{i[-1] * 1e3:.4f} mA'),
        ('DC current Y(V_ss) at |U|',
         f'{(abs(args.amplitude) - v_ss) / params.resistance_ohm * 1e3:.4f} mA'),
        ('steady polymer potential V_ss', f'{v_ss:.4f} V'),
        ('final polymer potential', f'{tr["polymer_voltage_v"][-1]:.4f} V'),
        ('peak |curvature|', f'{k_peak:.3f} 1/m'),
        ('steady curvature at V_ss', f'{float(act.static_curvature_1pm(v_ss, params)):.3f} 1/m'),
        ('peak |tip deflection|', f'{np.max(np.abs(tr["tip_deflection_m"])) * 1e3:.3f} mm'),
    ]
    u, v = tr['input_voltage_v'], tr['polymer_voltage_v']
    flips = np.flatnonzero(u[1:] * u[:-1] < 0)
    if flips.size:
        # Table 3's "initial current": at the reversal, (U_new - V)/R with V continuous
        k = int(flips[-1])
        i0 = abs(u[k + 1] - v[k]) / params.resistance_ohm
        rows.insert(3, ('current at last reversal (Table 3)',
                        f'{i0 * 1e3:.3f} mA at t = {tr["time_s"][k]:g} s'))
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f'{name:<{width}}  {value}')


def plot_trace(tr: dict[str, np.ndarray], path, title: str) -> None:
    """Plot voltages, current and curvature against time (paper Fig 5/6 style)."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    t = tr['time_s']
    axes[0].plot(t, tr['input_voltage_v'], label='input U')
    axes[0].plot(t, tr['polymer_voltage_v'], label='polymer V')
    axes[0].set_ylabel('voltage [V]')
    axes[0].legend(loc='best')
    axes[1].plot(t, tr['current_a'] * 1e3, color='tab:red')
    axes[1].set_ylabel('current [mA]')
    axes[2].plot(t, tr['curvature_1pm'], color='tab:green')
    axes[2].set_ylabel('curvature [1/m]')
    axes[2].set_xlabel('time [s]')
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
