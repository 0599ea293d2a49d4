"""sim_node start-up and responsiveness (issue 13, items 1 and 4), bounded to a few minutes.

1. Start to the first joint_states: with the compiled kernels cached (what the README's
   setup leaves, ``model.warmup``), and cold (an empty ``NUMBA_CACHE_DIR``: a first run from
   a fresh colcon install), whether the node said it was compiling while it did.
2. Parameter round trips at real_time_factor 1, 100 and 1000: the slowest of 20
   ``get_parameters`` calls and of 5 ``set_parameters`` calls, and the longest gap between
   /diagnostics messages (the goal: every answer within 0.5 s at any factor).

Run: ``python benchmarks/bench_startup.py [--skip-cold]`` in the venv (the installed
``sim_node`` console script; its own ROS_DOMAIN_ID, localhost discovery).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def sim_command() -> list[str]:
    exe = Path(sys.prefix) / 'bin' / 'sim_node'
    return [str(exe)] if exe.is_file() else [sys.executable, '-m', 'ipmc_motor_ros.nodes.sim_node']


def run_sim(env: dict[str, str], *ros_args: str, log: Path) -> subprocess.Popen:
    return subprocess.Popen([*sim_command(), '--ros-args', '-p', 'visualization_rate:=0.0',
                             *ros_args], env=env, stdout=log.open('w'),
                            stderr=subprocess.STDOUT)


def first_joint_states(node, ex, deadline_s: float) -> float:
    from sensor_msgs.msg import JointState
    got: list[float] = []
    sub = node.create_subscription(JointState, 'joint_states',
                                   lambda m: got.append(time.monotonic()), 10)
    end = time.monotonic() + deadline_s
    while not got and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    node.destroy_subscription(sub)
    return got[0] if got else float('nan')


def stop(p: subprocess.Popen) -> None:
    p.send_signal(signal.SIGINT)
    try:
        p.wait(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()


def startup(node, ex, env: dict[str, str], label: str, tmp: Path) -> None:
    log = tmp / f'{label}.log'
    t0 = time.monotonic()
    p = run_sim(env, log=log)
    t = first_joint_states(node, ex, 300.0) - t0
    stop(p)
    text = log.read_text()
    said = 'compiling the motor kernels (no compiled cache' in text
    print(f'start to first joint_states, {label:6s}: {t:6.1f} s'
          f'   said it was compiling: {"yes" if said else "no"}', flush=True)


def responsiveness(node, ex, env: dict[str, str], rtf: float, tmp: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    p = run_sim(env, '-p', f'real_time_factor:={rtf}', '-p', 'command_timeout:=0.0',
                log=tmp / f'rtf{rtf:g}.log')
    try:
        diag: list[float] = []
        node.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda m: diag.append(time.monotonic()), 10)
        client = AsyncParameterClient(node, 'sim_node')
        end = time.monotonic() + 120.0
        while not client.services_are_ready() and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        first_joint_states(node, ex, 120.0)

        def call(fut) -> float:
            t = time.monotonic()
            while not fut.done() and time.monotonic() - t < 60.0:
                ex.spin_once(timeout_sec=0.005)
            return time.monotonic() - t
        gets = [call(client.get_parameters(['publish_rate'])) for _ in range(20)]
        sets = [call(client.set_parameters([Parameter('load_torque', value=1e-7 * k)]))
                for k in range(5)]
        diag.clear()
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.02)
        gaps = [b - a for a, b in zip(diag, diag[1:])]
        print(f'real_time_factor {rtf:6g}: get_parameters max {max(gets) * 1e3:6.1f} ms, '
              f'set_parameters max {max(sets) * 1e3:6.1f} ms, /diagnostics gap max '
              f'{max(gaps) if gaps else float("nan"):4.2f} s', flush=True)
    finally:
        stop(p)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--skip-cold', action='store_true', help='no cold (compiling) start')
    args = ap.parse_args()
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    os.environ.update(env)
    rclpy.init()
    node = rclpy.create_node('bench_startup')
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        startup(node, ex, env, 'cached', tmp)
        if not args.skip_cold:
            startup(node, ex, dict(env, NUMBA_CACHE_DIR=str(tmp / 'empty_cache')), 'cold',
                    tmp)
        for rtf in (1.0, 100.0, 1000.0):
            responsiveness(node, ex, env, rtf, tmp)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == '__main__':
    main()
