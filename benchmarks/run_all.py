"""Run the benchmarks and write their figures: one command, nothing pasted by hand.

Runs each script of this directory in its own process (the same Python, the ROS
environment of ``scripts/env.sh`` filled in where it is missing), keeps what it printed,
and writes

* ``benchmarks/results/<date>.json``: the host, and per script its arguments, exit status,
  wall time and output;
* the results section of ``benchmarks/README.md`` (between its ``results:begin`` and
  ``results:end`` markers): a table of the runs and each script's output as printed.

Usage: ``python benchmarks/run_all.py [--quick] [--only NAME ...] [--no-write]``.
``--quick`` runs the short forms (about 5 minutes here); the default runs every script
but the 10 minute recorder soak (``--only bench_recorder_soak`` runs it).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
README = HERE / 'README.md'
BEGIN, END = '<!-- results:begin -->', '<!-- results:end -->'

#: (script, full arguments, quick arguments or None to skip it in --quick)
SCRIPTS = (
    ('bench_actuator', [], []),
    ('bench_motor', [], ['--quick']),
    ('bench_fem', [], []),
    ('bench_closed_loop', [], None),
    ('bench_sim_node', [], ['--free-only']),
    ('bench_startup', [], []),
    ('bench_recorder', [], None),
    ('bench_sweep', [], None),
    ('fault_reactions', [], None),
    ('identify_coverage', [], None),
    ('contact_sweep', [], None),
)
SOAK = ('bench_recorder_soak', [], None)


def environment() -> dict[str, str]:
    """Return the environment of a benchmark process (the venv's ROS variables set)."""
    env = dict(os.environ)
    prefix = sys.prefix
    env.setdefault('AMENT_PREFIX_PATH', prefix)
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('MPLBACKEND', 'Agg')
    env['PYTHONPATH'] = os.pathsep.join(p for p in (str(ROOT), env.get('PYTHONPATH')) if p)
    return env


def run(name: str, args: list[str], env: dict[str, str]) -> dict:
    """Run one script; return what it printed, its status and its wall time."""
    cmd = [sys.executable, str(HERE / f'{name}.py'), *args]
    print(f'running {" ".join([name + ".py", *args])} ...', flush=True)
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    took = time.monotonic() - t0
    print(f'  exit {proc.returncode} after {took:.0f} s', flush=True)
    return {'script': f'{name}.py', 'args': args, 'exit_status': proc.returncode,
            'seconds': round(took, 1), 'stdout': proc.stdout,
            'stderr_tail': proc.stderr[-2000:] if proc.returncode else ''}


def section(result: dict) -> str:
    """Return the README's results section of one harness run (Markdown)."""
    host = result['host']
    how = 'python benchmarks/run_all.py' + (' --quick' if result['quick'] else '')
    lines = [BEGIN, '', f"Written by `{how}` on {result['date']} ({host['cpus']} cores, "
             f"Python {host['python']}, {host['machine']}); `results/{result['date']}.json` "
             'holds the same.', '',
             '| script | arguments | exit | wall s |', '|---|---|---|---|']
    for r in result['runs']:
        lines.append(f"| `{r['script']}` | {' '.join(r['args']) or '-'} | {r['exit_status']} | "
                     f"{r['seconds']:.0f} |")
    for r in result['runs']:
        label = ' '.join([r['script'], *r['args']])
        lines += ['', f'### `{label}`', '',
                  '```text', (r['stdout'].rstrip() or '(no output)'), '```']
        if r['exit_status']:
            lines += ['', 'It failed; the end of its error output:', '', '```text',
                      r['stderr_tail'].rstrip(), '```']
    lines += ['', END]
    return '\n'.join(lines)


def write(result: dict) -> None:
    """Write the JSON record and the README's results section."""
    out = HERE / 'results'
    out.mkdir(exist_ok=True)
    (out / f"{result['date']}.json").write_text(json.dumps(result, indent=1) + '\n')
    text = README.read_text()
    new = section(result)
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        text = head + new + rest.split(END, 1)[1]
    else:
        text = text.rstrip('\n') + '\n\n## Latest results\n\n' + new + '\n'
    README.write_text(text)


def main() -> int:
    """Run the chosen scripts; write the results unless told not to."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--quick', action='store_true', help='the short form of each script')
    ap.add_argument('--only', nargs='+', metavar='NAME', help='these scripts alone')
    ap.add_argument('--no-write', action='store_true', help='print, write nothing')
    args = ap.parse_args()
    known = {s[0]: s for s in (*SCRIPTS, SOAK)}
    if args.only:
        unknown = [n for n in args.only if n not in known]
        if unknown:
            print(f'error: no benchmark {", ".join(unknown)} (known: {", ".join(known)})',
                  file=sys.stderr)
            return 2
        chosen = [known[n] for n in args.only]
    else:
        chosen = list(SCRIPTS)
    env = environment()
    runs = []
    for name, full, quick in chosen:
        if args.quick and quick is None and not args.only:
            continue
        runs.append(run(name, quick if args.quick and quick is not None else full, env))
    result = {'date': datetime.date.today().isoformat(), 'quick': args.quick,
              'host': {'cpus': os.cpu_count(), 'python': platform.python_version(),
                       'machine': platform.machine()},
              'runs': runs}
    if not args.no_write:
        write(result)
        print(f'wrote benchmarks/results/{result["date"]}.json and the results section of '
              'benchmarks/README.md')
    return 1 if any(r['exit_status'] for r in runs) else 0


if __name__ == '__main__':
    sys.exit(main())
