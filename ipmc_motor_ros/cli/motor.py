"""``ipmc-motor motor`` and ``ipmc-motor characterize``: whole-motor runs from the shell."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..model import faults as fl
from ..model import motor as mm
from ..model.drive import MotorDrive, OpenLoopDrive
from ..model.errors import ModelError
from ..settings.driver import DriverSettings
from ..settings.sim import SimSettings
from . import CliError
from .common import (
    float_in,
    int_in,
    positive_float,
    pyplot,
    save_figure,
    setting_flags,
    writable_path,
    write_csv,
)


def motor_csv_header(n: int) -> list[str]:
    """Return the CSV header of ``ipmc-motor motor`` for n actuators."""
    cols = ['time_s', 'rotor_angle_rad', 'rotor_speed_radps', 'rotor_torque_nm']
    for k in range(1, n + 1):
        cols += [f'voltage_{k}_v', f'current_{k}_a', f'curvature_{k}_1pm',
                 f'tip_deflection_{k}_m', f'contact_force_{k}_n']
    return cols


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``motor`` and ``characterize`` subcommands."""
    p = sub.add_parser(
        'motor', help='run the whole motor open loop (paper Fig 11)',
        description='Run the whole IPMC motor on the paper\'s open-loop drive (eq 7) and '
                    'write CSV and a Fig 11 style plot.')
    p.add_argument('--config', default='paper_stepping', metavar='NAME',
                   help='motor config: a shipped name (%(default)s, paper_literal) or a YAML '
                        'path')
    p.add_argument('--duration', type=float_in(0.0, 1000.0, low_open=True), default=None,
                   metavar='S', help='simulated seconds, (0, 1000] (default 50; with --live: '
                                     'until Ctrl-C)')
    # (driver_node's and sim_node's parameters of the same names, from their settings)
    setting_flags(p, DriverSettings, ['amplitude_v', 'period_s'])
    setting_flags(p, SimSettings, ['load_torque_nm'], notes={
        'load_torque_nm': 'positive resists the rotation; write a negative value with an '
                          'exponent as --load-torque=-1e-7'})
    p.add_argument('--fault', action='append', default=[], metavar='TARGET:WORD[=V][@T]',
                   help='inject a fault from simulated time T (default 0; repeatable): '
                        'K:resistance=F, K:open, K:short, K:dehydration=RATE, K:stuck for '
                        'actuator K (1-based; K:open=false clears), encoder:dropout, '
                        'encoder:frozen, encoder:noise=COUNTS, command:delay=S; the CSV '
                        'then has an encoder_angle_rad column (docs/faults.md)')
    p.add_argument('--live', action='store_true',
                   help='run in real time and serve the motor to Foxglove (WebSocket): '
                        'state channels, the 3D scene, the drive as parameters; open '
                        'config/foxglove_layout.json there (docs/live.md)')
    p.add_argument('--host', default='127.0.0.1', metavar='ADDR',
                   help='with --live: the address to listen on (default %(default)s; '
                        '0.0.0.0 for every interface)')
    p.add_argument('--port', type=int_in(0, 65535), default=8765, metavar='N',
                   help='with --live: the port (default %(default)s; 0 = any free one)')
    p.add_argument('--csv', default=None, metavar='PATH')
    p.add_argument('--plot', default=None, metavar='PATH')
    p.add_argument('--cache-dir', default=None, metavar='DIR',
                   help='reduced-model cache (default: the mechanics config\'s)')
    p.set_defaults(func=run_motor)

    c = sub.add_parser(
        'characterize', help='speed vs Ts and pull-out torque curves (CSV + PNG)',
        description='Sweep the step rate and the load torque of the open-loop drive: speed '
                    'against Ts and the pull-out curve, as a stepper-motor datasheet shows. '
                    'Runs the shipped study config/sweeps/characterize.yaml on Dask.')
    c.add_argument('--config', default=None, metavar='NAME',
                   help='motor config (default: the study\'s, paper_stepping)')
    c.add_argument('--out', default='characterization', metavar='DIR')
    c.add_argument('--periods', default=None, metavar='LIST',
                   help='comma-separated Ts values in s (default: the study\'s)')
    c.add_argument('--max-load', type=positive_float, default=None, metavar='NM',
                   help='top of the load grid (default: the study\'s); the grid keeps its '
                        'count of loads')
    c.add_argument('--loads', type=int_in(2, 1000), default=None, metavar='N',
                   help='how many load torques, 0 to the top evenly spaced (default: the '
                        'study\'s): the pull-out torque\'s resolution is top / (N - 1)')
    c.add_argument('--workers', type=int, default=None, metavar='N',
                   help='local Dask workers (default: one per core)')
    c.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='an existing Dask scheduler instead of a local cluster')
    c.add_argument('--cache-dir', default=None, metavar='DIR')
    c.set_defaults(func=run_characterize)


def _drive_settings(args: argparse.Namespace, sim: mm.MotorSimulator) -> DriverSettings:
    """Return driver_node's settings for ``sim``'s motor with the drive flags; set the load.

    What driver_node would run with ``-p amplitude:=... -p period:=...``: the motor
    config's drive, the shipped open loop; refused as the node refuses (CliError naming
    the flag).
    """
    over = {k: v for k in ('amplitude_v', 'period_s') if (v := getattr(args, k)) is not None}
    try:
        settings = DriverSettings.for_model(sim.config, **over)
        if args.load_torque_nm is not None:
            sim.load_torque_nm = args.load_torque_nm
    except ModelError as exc:
        raise CliError(str(exc).replace('amplitude (', '--amplitude (', 1)
                       .replace('load torque ', '--load-torque ', 1)) from None
    return settings


def _simulator(config: str, cache_dir: str | None) -> mm.MotorSimulator:
    try:
        return mm.MotorSimulator(mm.load_motor_config(config), cache_dir=cache_dir)
    except ModelError as exc:
        raise CliError(str(exc)) from None


def _shipped_sim(cfg: mm.MotorConfig) -> SimSettings:
    """Return sim_node's settings for ``cfg`` as it starts with no overrides."""
    try:
        return SimSettings.for_model(cfg)
    except ModelError as exc:
        raise CliError(f'{cfg.name}: as sim_node would run it: {exc}') from None


def run_motor(args: argparse.Namespace) -> int:
    """Execute ``ipmc-motor motor``."""
    if args.live:
        return run_live(args)
    if args.duration is None:
        args.duration = 50.0
    csv_path = writable_path(args.csv, 'CSV file') if args.csv else None
    plot_path = writable_path(args.plot, 'plot') if args.plot else None
    sim = _simulator(args.config, args.cache_dir)
    cfg = sim.config
    drive = OpenLoopDrive.from_settings(_drive_settings(args, sim).drive)
    dt = cfg.time_step_s
    n = int(round(args.duration / dt))
    if n < 1:
        raise CliError(f'--duration {args.duration} is shorter than one step ({dt} s)')
    try:
        timed = [fl.parse_fault(text, cfg.n_actuators) for text in args.fault]
    except ModelError as exc:
        raise CliError(str(exc)) from None
    t0 = time.perf_counter()
    if timed:
        tr = fl.run_with_faults(sim, drive.series(n, dt), dt, timed,
                                 _shipped_sim(cfg).encoder_model())
    else:
        tr = sim.run(drive.series(n, dt), dt)
    wall = time.perf_counter() - t0
    ang = tr['rotor_angle_rad']
    print(f'config            {cfg.name} ({Path(cfg.source).name})')
    print(f'drive             U = {drive.amplitude_v:g} V, Ts = {drive.period_s:g} s, '
          f'load {sim.load_torque_nm:g} N m')
    print(f'simulated         {args.duration:g} s in {wall:.2f} s '
          f'({args.duration / max(wall, 1e-9):.0f}x real time)')
    print(f'rotor angle       {math.degrees(ang[-1]):.1f} deg '
          f'({ang[-1] / cfg.stage_angle_rad:.2f} stages of '
          f'{math.degrees(cfg.stage_angle_rad):g} deg)')
    print(f'mean speed        {ang[-1] / tr["time_s"][-1]:.4f} rad/s')
    for f in timed:
        what = f'actuator {f.index + 1}' if f.target == 'actuator' else f.target
        print(f'fault             from {f.at_s:g} s: {what} {f.name} = {f.value}')
    if timed:
        enc = tr['encoder_angle_rad']
        seen = enc[np.isfinite(enc)]
        print(f'encoder           last reading {math.degrees(seen[-1]):.1f} deg'
              if seen.size else 'encoder           no reading (dropout)')
    print(f'peak |current|    {np.max(np.abs(tr["current_a"])) * 1e3:.2f} mA')
    print(f'peak contact      {np.max(tr["contact_force_n"]) * 1e3:.4f} mN')
    print(f'deepest penetration {sim.deepest_penetration_m * 1e6:.3f} um '
          f'(any two solids: a strip into the rotor or another strip; goal < 1 um)')
    ratio = sim.peak_compression_n / sim.euler_load_n
    held = ': it buckles unless its tip is held (modelled, in its plane)'
    print(f'peak compression  {sim.peak_compression_n * 1e3:.4f} mN of a strip '
          f'({ratio:.2f} x its clamped-free Euler load {sim.euler_load_n * 1e3:.2f} mN'
          f'{held if ratio > 1.0 else ""})')
    turn = sim.peak_turn_rad
    print(f'largest turn      {math.degrees(turn):.2f} deg of a strip\'s tangent, clamp to tip '
          f'(from {math.degrees(mm.SELF_CONTACT_TURN_RAD):.0f} deg it could touch itself)')
    if turn >= mm.SELF_CONTACT_TURN_RAD:
        print(f'warning: a strip turned {math.degrees(turn):.1f} deg end to end: it may touch '
              'itself, which the model does not hold (no self-contact is solved)')
    print(f'largest stretch   {sim.peak_stretch_m * 1e6:.3f} um (axial, of the '
          f'inextensible mid-line; goal < 10 um)')
    strain, limit = sim.peak_surface_strain, sim.surface_strain_limit
    print(f'surface strain    {strain * 100:.4f} % at most (identified up to '
          f'{limit * 100:.4f} %)')
    if strain > limit:
        print(f'warning: the electrodes were strained to {strain * 100:.4f} %, beyond the '
              f'{limit * 100:.4f} % of the paper\'s strips at 2.5 V: the model extrapolates '
              'there (the electrodes\' resistance changes with strain, not modelled)')
    stats = sim.contact_stats
    if stats['solver_failures'] or stats['region_exits']:
        print(f"warning: {stats['solver_failures']} contact solves failed, "
              f"{stats['region_exits']} steps a strip left its contact region")
    if csv_path is not None:
        cols = [tr['time_s'], ang, tr['rotor_speed_radps'], tr['rotor_torque_nm']]
        for k in range(cfg.n_actuators):
            cols += [tr['input_voltage_v'][:, k], tr['current_a'][:, k],
                     tr['curvature_1pm'][:, k], tr['tip_deflection_m'][:, k],
                     tr['contact_force_n'][:, k]]
        header = motor_csv_header(cfg.n_actuators)
        if timed:
            header, cols = header + ['encoder_angle_rad'], cols + [tr['encoder_angle_rad']]
        write_csv(csv_path, header, cols)
        print(f'wrote {csv_path}')
    if plot_path is not None:
        plot_motor(tr, plot_path, f'{cfg.name}: U = {drive.amplitude_v:g} V, '
                                  f'Ts = {drive.period_s:g} s')
        print(f'wrote {plot_path}')
    return 0


#: Ticks per second of a live run (the phase voltages held over each; sim_node's
#: publish rate). Its state and scene rates are sim_node's live_rate and live_scene_rate.
LIVE_TICK_HZ = 100.0


def run_live(args: argparse.Namespace) -> int:
    """Execute ``ipmc-motor motor --live``: the model in real time on a Foxglove server."""
    for flag, given in (('--csv', args.csv), ('--plot', args.plot), ('--fault', args.fault)):
        if given:
            raise CliError(f'{flag} is not taken with --live (a live run is changed while '
                           'it runs: record it with sim_node and recorder_node instead)')
    from ..live import sdk_missing
    missing = sdk_missing()
    if missing:
        raise CliError(missing)
    from ..live.controls import model_controls
    from ..live.server import LiveError, LiveServer
    from ..model.state_fields import default_actuator_names

    sim = _simulator(args.config, args.cache_dir)
    cfg = sim.config
    drive = MotorDrive(cfg, _drive_settings(args, sim).drive)
    dt = cfg.time_step_s
    substeps = max(1, int(round(1.0 / (LIVE_TICK_HZ * dt))))
    names = default_actuator_names(cfg.n_actuators)
    shipped = _shipped_sim(cfg)

    def log(level: str, text: str) -> None:
        print(f'[{level}] {text}', file=sys.stderr if level != 'info' else sys.stdout,
              flush=True)

    try:
        server = LiveServer(model_controls(sim, drive, on_change=lambda t: log('warn', t)),
                            host=args.host, port=args.port, name=f'ipmc_motor {cfg.name}',
                            log=log, state_rate_hz=shipped.live_rate_hz,
                            scene_rate_hz=shipped.live_scene_rate_hz)
    except LiveError as exc:
        raise CliError(str(exc)) from None
    print(f'live view of {cfg.name}: ws://{args.host}:{server.port} (Foxglove: Open '
          f'connection, Foxglove WebSocket; layout config/foxglove_layout.json; Ctrl-C '
          f'ends)', flush=True)
    wall0, mono0 = time.time(), time.monotonic()
    behind_said = False
    try:
        while args.duration is None or sim.time_s < args.duration - 0.5 * dt:
            server.serve()
            state = sim.advance(dt, substeps, drive.voltages(sim.time_s))
            now = time.monotonic()
            try:
                server.publish(now, state, sim, names, wall0 + sim.time_s)
            except Exception as exc:  # never let the view stop the run (as sim_node)
                log('error', f'live view not sent at t = {sim.time_s:.3f} s: {exc}')
            lag = now - (mono0 + sim.time_s)
            if lag < 0.0:
                time.sleep(-lag)
            elif lag > 1.0:                   # slower than real time: no catching up
                if not behind_said:
                    log('warn', f'the model runs slower than real time here ({lag:.1f} s '
                                'behind); the live view shows it as it comes')
                    behind_said = True
                mono0 += lag
    except KeyboardInterrupt:
        pass
    except ModelError as exc:
        raise CliError(f'the run stopped at t = {sim.time_s:.3f} s: {exc}') from None
    finally:
        server.stop()
    print(f'live run ended at t = {sim.time_s:.2f} s: rotor at '
          f'{math.degrees(sim.state.rotor_angle_rad):.1f} deg, {server.published} state '
          f'messages and {server.scenes} scenes sent', flush=True)
    return 0


def plot_motor(tr: dict[str, np.ndarray], path: Path, title: str) -> None:
    """Fig 11 style: phase voltages, contact forces, curvatures, rotor angle."""
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    t = tr['time_s']
    n = tr['input_voltage_v'].shape[1]
    for k in range(n):
        style = dict(label=f'actuator {k + 1}', linestyle='-' if k < 2 else '--')
        axes[0].plot(t, tr['input_voltage_v'][:, k], **style)
        axes[1].plot(t, tr['contact_force_n'][:, k] * 1e3, **style)
        axes[2].plot(t, tr['curvature_1pm'][:, k], **style)
    axes[3].plot(t, np.degrees(tr['rotor_angle_rad']), color='k')
    labels = ('phase voltage [V]', 'contact force [mN]', 'curvature [1/m]', 'rotor angle [deg]')
    for ax, lab in zip(axes, labels):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc='upper right', ncol=n, fontsize=8)
    axes[3].set_xlabel('time [s]')
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def run_characterize(args: argparse.Namespace) -> int:
    """Execute ``ipmc-motor characterize``: the shipped characterize study, then its curves."""
    from ..model.config import load_yaml
    from ..studies.engine import run_study
    from ..studies.plot import pull_out_curve
    from ..studies.results import journal_path, read_frame
    from ..studies.spec import StudyError, spec_from_mapping, spec_path

    data = load_yaml(spec_path('characterize'))
    if args.config:
        data['model_config'] = args.config
    if args.periods is not None:
        try:
            periods = sorted({float(x) for x in args.periods.split(',') if x.strip()})
        except ValueError:
            raise CliError(f'--periods {args.periods!r}: expected comma-separated numbers') \
                from None
        if not periods:
            raise CliError(f'--periods {args.periods!r}: no value')
        data['grid']['drive.period_s'] = {'values': periods}
    if args.max_load is not None:
        data['grid']['rotor.load_torque_nm']['stop'] = args.max_load
    if args.loads is not None:
        data['grid']['rotor.load_torque_nm']['count'] = args.loads
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f'cannot create {out}: {exc.strerror or exc}') from None
    speed_csv = writable_path(out / 'speed_vs_period.csv', 'CSV file')
    pull_csv = writable_path(out / 'pull_out.csv', 'CSV file')
    results = out / 'results.parquet'
    try:
        spec = spec_from_mapping(data, source='characterize.yaml')
        print(f'characterising {spec.model_config}: study {spec.name} -> {results}')
        # a rerun into the same directory resumes (a finished table, or a killed run's
        # journal); a table of another motor or spec is refused
        run_study(spec, results, scheduler=args.scheduler, workers=args.workers,
                  resume=results.exists() or journal_path(results).exists(),
                  progress=sys.stderr.isatty(), cache_dir=args.cache_dir)
        frame = read_frame(results)
    except StudyError as exc:
        raise CliError(str(exc)) from None
    good = frame[~frame['failed'].astype(bool)]
    if len(good) < len(frame):
        print(f'{len(frame) - len(good)} of {len(frame)} points failed (see {results})')
    free = good[good['rotor.load_torque_nm'] == 0.0].sort_values('drive.period_s')
    ts = free['drive.period_s'].to_numpy(float)
    speed = free['steady_speed_radps'].to_numpy(float)
    full = (free['stages_missed'] == 0).to_numpy()
    pull_ts, pull = pull_out_curve(good)
    pull_by_ts = dict(zip(pull_ts, pull, strict=True))
    pull = np.array([pull_by_ts.get(t, 0.0) if f else 0.0 for t, f in zip(ts, full,
                                                                          strict=True)])
    print(f'{"Ts [s]":>8} {"rate [1/s]":>11} {"speed [rad/s]":>14} {"full steps":>11} '
          f'{"pull-out [N m]":>15}')
    for t, v, f, tq in zip(ts, speed, full, pull, strict=True):
        print(f'{t:8.2f} {2.0 / t:11.4f} {v:14.4f} {str(bool(f)):>11} {tq:15.3e}')
    write_csv(speed_csv, ['period_s', 'step_rate_hz', 'mean_speed_radps', 'full_steps'],
              [ts, 2.0 / ts, speed, full.astype(float)])
    write_csv(pull_csv, ['period_s', 'step_rate_hz', 'pull_out_torque_nm'],
              [ts, 2.0 / ts, pull])
    stage = mm.load_motor_config(spec.model_config).stage_angle_rad
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(ts, speed, 'o-', label='simulated (after the first stage)')
    a1.plot(ts, stage * 2 / ts, 'k--', label='full steps (2 stages per Ts)')
    a1.set_xlabel('Ts [s]')
    a1.set_ylabel('mean speed [rad/s]')
    a1.legend()
    a2.plot(2.0 / ts, pull * 1e9, 's-')
    a2.set_xlabel('step rate [stages/s]')
    a2.set_ylabel('pull-out torque [nN m]')
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f'{spec.model_config}: open-loop characterisation')
    fig.tight_layout()
    png = out / 'characterization.png'
    save_figure(fig, png)
    plt.close(fig)
    print(f'wrote {speed_csv}, {pull_csv}, {png}')
    return 0
