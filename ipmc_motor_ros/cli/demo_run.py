"""The full motor demo: sim_node, driver_node and recorder_node as separate processes.

Sequence: start the recorder (bag under ``runs/``), the driver (paper's open-loop drive,
on simulated time) and the sim (``start_paused``); wait until every node is up and the
recorder is subscribed; unpause the sim; print progress from ``joint_states``; after
``duration_s`` of simulated time stop driver, sim and recorder with SIGINT (the recorder
finishes the bag); plot the bag and print its summary. Any failure (a node that dies or
does not come up, no progress, an unreadable bag, a motor that made far fewer steps than
the drive asks for) gives a non-zero exit status and says what failed.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

NODES = ('recorder_node', 'driver_node', 'sim_node')


class DemoError(Exception):
    """Something in the demo failed; the message says what."""


@dataclass
class Child:
    """A node process and where its output goes."""

    name: str
    proc: subprocess.Popen
    log: Path


def _spawn(name: str, params: dict[str, str], log_dir: Path, env: dict[str, str]) -> Child:
    args = [sys.executable, '-m', f'ipmc_motor_ros.nodes.{name}', '--ros-args']
    for key, value in params.items():
        args += ['-p', f'{key}:={value}']
    log = log_dir / f'{name}.log'
    fh = log.open('w')
    # cwd: the log directory, so that `python -m` imports the installed package (the one
    # whose kernels the install compiled), not a source tree the demo was started in; a
    # source tree's copy has no compiled cache and spent ~50 s compiling at the sim's first
    # tick, past the progress budget (the intermittent "no progress" failure)
    proc = subprocess.Popen(args, stdout=fh, stderr=subprocess.STDOUT, env=env,
                            cwd=log_dir, start_new_session=True)
    fh.close()
    return Child(name, proc, log)


def _absolute(model_config: str) -> str:
    """Return a motor YAML path as an absolute path (a shipped name unchanged)."""
    p = Path(model_config)
    return str(p.resolve()) if p.suffix in ('.yaml', '.yml') or p.exists() else model_config


def _tail(path: Path, lines: int = 15) -> str:
    try:
        text = path.read_text(errors='replace').splitlines()
    except OSError:
        return ''
    return '\n'.join('    ' + t for t in text[-lines:])


def _stop(child: Child, timeout_s: float) -> int:
    if child.proc.poll() is None:
        child.proc.send_signal(signal.SIGINT)
        try:
            child.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            child.proc.kill()
            child.proc.wait(5)
            raise DemoError(f'{child.name} did not stop within {timeout_s:g} s of SIGINT '
                            f'(killed); its log:\n{_tail(child.log)}') from None
    return child.proc.returncode


def run_demo(duration_s: float = 50.0, real_time_factor: float = 5.0,
             runs_dir: str | Path = 'runs', model_config: str = 'paper_stepping',
             startup_timeout_s: float = 120.0, out=print) -> Path:
    """Run the demo; return the bag directory. Raises DemoError on any failure."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_srvs.srv import SetBool

    stamp = datetime.now().strftime('%Y%m%d-%H%M%S')
    run_dir = Path(runs_dir) / f'demo-{stamp}'
    bag_dir = run_dir / 'bag'
    log_dir = run_dir / 'logs'
    try:
        log_dir.mkdir(parents=True, exist_ok=False)
    except OSError as exc:
        raise DemoError(f'cannot create the run directory {run_dir}: '
                        f'{exc.strerror or exc}') from None
    env = dict(os.environ)
    children: list[Child] = []
    out(f'demo: {duration_s:g} s of simulated time at {real_time_factor:g}x real time, '
        f'model {model_config}; node logs in {log_dir}')
    context = rclpy.Context()
    rclpy.init(context=context, args=[])
    node = rclpy.create_node('ipmc_demo_monitor', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    latest: dict[str, float] = {}

    def on_joint_state(msg: JointState) -> None:
        # elapsed from the first stamp: simulated time, or wall time at real_time_factor 1
        if msg.name and msg.position:
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            t0 = latest.setdefault('t0', stamp)
            latest['t'] = stamp - t0
            latest['angle'] = msg.position[0]

    node.create_subscription(JointState, 'joint_states', on_joint_state, 1000)
    pause = node.create_client(SetBool, '/sim_node/pause')
    enable = node.create_client(SetBool, '/driver_node/enable')
    try:
        # off the wall clock the sim publishes /clock and the others follow it
        sim_time = 'true' if real_time_factor != 1.0 else 'false'
        # (absolute paths: the nodes run in the log directory)
        children.append(_spawn('recorder_node', {'output': str(bag_dir.resolve()),
                                                 'use_sim_time': sim_time}, log_dir, env))
        # disabled until the sim runs, so the drive's phase starts with the simulation
        children.append(_spawn('driver_node', {'use_sim_time': sim_time,
                                               'start_enabled': 'false'}, log_dir, env))
        children.append(_spawn('sim_node', {'real_time_factor': repr(float(real_time_factor)),
                                            'model_config': _absolute(model_config),
                                            'start_paused': 'true'}, log_dir, env))

        def check_alive() -> None:
            for c in children:
                if c.proc.poll() is not None:
                    raise DemoError(f'{c.name} exited early with status {c.proc.returncode}; '
                                    f'its log:\n{_tail(c.log)}')

        out('demo: waiting for the nodes to come up ...')
        deadline = time.monotonic() + startup_timeout_s
        while True:
            check_alive()
            ready = (pause.service_is_ready() and enable.service_is_ready()
                     and node.count_publishers('phase_voltages') >= 1
                     and node.count_subscribers('phase_voltages') >= 2    # sim + recorder
                     and node.count_subscribers('joint_states') >= 2)    # recorder + us
            if ready:
                break
            if time.monotonic() > deadline:
                raise DemoError(f'the nodes did not come up within {startup_timeout_s:g} s')
            executor.spin_once(timeout_sec=0.1)
        time.sleep(0.5)        # one more discovery round of the recorder (0.2 s period)
        for client, data, what in ((pause, False, 'unpause sim_node (~/pause)'),
                                   (enable, True, 'enable driver_node (~/enable)')):
            future = client.call_async(SetBool.Request(data=data))
            executor.spin_until_future_complete(future, timeout_sec=10.0)
            if not future.done() or not future.result().success:
                raise DemoError(f'could not {what}')
        out('demo: running (rotor angle from joint_states)')
        t_wall0 = time.monotonic()
        next_report = 0.0
        wall_budget = 30.0 + 3.0 * duration_s / max(real_time_factor, 0.1)
        while latest.get('t', -1.0) < duration_s:
            check_alive()
            executor.spin_once(timeout_sec=0.1)
            if 't' in latest and latest['t'] >= next_report:
                deg = math.degrees(latest['angle'])
                out(f'  t = {latest["t"]:5.1f} s   rotor {deg:7.1f} deg '
                    f'({deg / 90.0:4.1f} stages)')
                next_report += 5.0
            if time.monotonic() - t_wall0 > wall_budget:
                raise DemoError(f'no progress: simulated time {latest.get("t", 0):.1f} s after '
                                f'{wall_budget:.0f} s of wall time')
        out('demo: stopping driver, sim and recorder ...')
        for name in ('driver_node', 'sim_node', 'recorder_node'):
            child = next(c for c in children if c.name == name)
            rc = _stop(child, 30.0)
            if rc != 0:
                raise DemoError(f'{name} exited with status {rc}; its log:\n{_tail(child.log)}')
        return bag_dir
    finally:
        for c in children:
            if c.proc.poll() is None:
                c.proc.kill()
                c.proc.wait(5)
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)


def report(bag_dir: Path, duration_s: float, period_s: float, out=print) -> int:
    """Plot the bag, print its summary and file locations; return the number of stages."""
    from ..bag.errors import BagError
    from ..bag.reader import BagReader
    from ..runs.analysis import load_run, summarize
    from ..runs.plot import plot_run

    try:
        with BagReader(bag_dir) as reader:
            count = reader.message_count
            topics = sorted(reader.topics)
        data = load_run(bag_dir)
        summary = summarize(data, messages=count)
        figures = plot_run(data, bag_dir.parent, title=f'IPMC motor demo ({bag_dir.parent.name})')
    except BagError as exc:
        raise DemoError(f'the recorded bag is not usable: {exc}') from None
    out(f'recorded {count} messages on {len(topics)} topics: {", ".join(topics)}')
    out('run summary:')
    for line in summary.lines():
        out(f'  {line}')
    expected = 2.0 * duration_s / period_s
    # every stage the drive completed must show (one less allowed: the last may be cut off)
    if summary.steps < math.floor(expected) - 1:
        raise DemoError(f'the motor made {summary.steps} steps; the drive asks for about '
                        f'{expected:.0f} in {duration_s:g} s')
    out('files:')
    out(f'  bag      {bag_dir}  (ros2 bag play / Foxglove / ipmc-motor replay)')
    for f in figures:
        out(f'  figure   {f}')
    out(f'  logs     {bag_dir.parent / "logs"}')
    return summary.steps
