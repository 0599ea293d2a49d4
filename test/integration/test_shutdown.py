"""Ctrl-C and SIGTERM to the whole process group, as a terminal and ros2 launch send them.

sim_node and driver_node in one process group (as under ``ros2 launch``), signalled
repeatedly: during their imports and start, and while running. Each exits 0, without a
traceback or an abort, and the driver's 0 V is delivered before it goes.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

rclpy = pytest.importorskip('rclpy')
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402


def console(name):
    exe = Path(sys.prefix) / 'bin' / name
    if not exe.is_file():
        pytest.skip(f'{name} is not installed as a console script here')
    return [str(exe)]


def start_group(tmp_path, env):
    """Start sim_node and driver_node in a new process group; return (procs, pgid)."""
    logs = {n: open(tmp_path / f'{n}.log', 'w') for n in ('sim_node', 'driver_node')}
    sim = subprocess.Popen(console('sim_node') + ['--ros-args', '-p', 'visualization_rate:=0.0'],
                           stdout=logs['sim_node'], stderr=subprocess.STDOUT, env=env,
                           cwd=tmp_path, process_group=0)
    drv = subprocess.Popen(console('driver_node'), stdout=logs['driver_node'],
                           stderr=subprocess.STDOUT, env=env, cwd=tmp_path,
                           process_group=sim.pid)
    return {'sim_node': sim, 'driver_node': drv}, sim.pid


def finish(procs, tmp_path):
    out = {}
    for name, p in procs.items():
        try:
            p.wait(timeout=60)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
        out[name] = (p.returncode, (tmp_path / f'{name}.log').read_text())
    return out


def assert_clean(out):
    for name, (code, log) in out.items():
        assert code == 0, f'{name} exited {code}:\n{log[-3000:]}'
        for bad in ('Traceback', 'Fatal Python error', 'terminate called', 'KeyboardInterrupt'):
            assert bad not in log, f'{name}: {bad}\n{log[-3000:]}'


@pytest.mark.parametrize('signals', [
    (signal.SIGINT, signal.SIGINT, signal.SIGINT),
    (signal.SIGINT, signal.SIGTERM),
    (signal.SIGTERM, signal.SIGTERM),
])
def test_signals_to_the_group_while_running(signals, ros_env, rclpy_context, tmp_path):
    probe = Node('shutdown_probe', context=rclpy_context)
    volts = []
    probe.create_subscription(Float64MultiArray, 'phase_voltages', volts.append, 100)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(probe)
    procs, pgid = start_group(tmp_path, ros_env)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not (volts and np.any(volts[-1].data)):
            ex.spin_once(timeout_sec=0.05)
        assert volts and np.any(volts[-1].data), 'the driver never drove'
        for sig in signals:                 # in quick succession, as a terminal and launch
            os.killpg(pgid, sig)
            time.sleep(0.05)                # (the signals' spacing, not a wait for a state)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and any(p.poll() is None for p in procs.values()):
            ex.spin_once(timeout_sec=0.05)
        for _ in range(10):                 # what was in flight
            ex.spin_once(timeout_sec=0.02)
    finally:
        out = finish(procs, tmp_path)
        ex.shutdown()
        probe.destroy_node()
    assert_clean(out)
    assert 'published 0 V' in out['driver_node'][1]
    assert not np.any(volts[-1].data), 'the last phase_voltages were not 0 V'


@pytest.mark.parametrize('delay_s', [0.2, 1.0, 2.5])
def test_signals_to_the_group_while_starting(delay_s, ros_env, tmp_path):
    # during the imports (numpy, numba, rclpy), the model build, the first spin
    procs, pgid = start_group(tmp_path, ros_env)
    time.sleep(delay_s)                      # (when to signal: the point of the test)
    os.killpg(pgid, signal.SIGINT)
    time.sleep(0.05)
    os.killpg(pgid, signal.SIGINT)
    assert_clean(finish(procs, tmp_path))


@pytest.fixture(scope='module')
def short_bag(tmp_path_factory):
    from bag_helpers import write_positions
    bag = tmp_path_factory.mktemp('replayed') / 'bag'
    write_positions(bag, 3000)                  # 3 s of joint_states
    return bag


@pytest.mark.parametrize('delay_s', [0.15, 0.6])
@pytest.mark.parametrize('node', ['recorder_node', 'replay_node'])
def test_the_bag_tools_signalled_while_starting(node, delay_s, short_bag, ros_env, tmp_path):
    # a signal during the imports or the start sets the stop flag: a clean, short exit
    args = (['-p', f'output:={tmp_path / "rec"}'] if node == 'recorder_node'
            else ['-p', f'bag:={short_bag}'])
    log = open(tmp_path / f'{node}.log', 'w')
    proc = subprocess.Popen(console(node) + ['--ros-args'] + args, stdout=log,
                            stderr=subprocess.STDOUT, env=ros_env, cwd=tmp_path,
                            process_group=0)
    time.sleep(delay_s)                      # (when to signal: the point of the test)
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    assert_clean(finish({node: proc}, tmp_path))


@pytest.mark.parametrize('node, when, later_s', [('sim_lifecycle_node', 'build', 3.0)])
def test_a_signal_during_the_kernel_compile_ends_it_at_once(node, when, later_s, ros_env,
                                                            tmp_path):
    # an empty numba cache: the compile of a first run from a fresh install (~a minute);
    # the managed node compiles in its configure, asked for here. Signalled while the
    # model's build compiles (later_s after configure), the process ends at once, never a
    # traceback (an exception cut numba's compile short and broke it: a RuntimeError at
    # exit). By hand: when='notice' waits for the kernels' compile notice (45 s a case),
    # node='sim_node' compiles in its constructor; test/ros/test_signals.py tests the guard
    env = dict(ros_env, NUMBA_CACHE_DIR=str(tmp_path / 'empty_cache'))
    log_path = tmp_path / 'sim_node.log'
    with open(log_path, 'w') as log:
        proc = subprocess.Popen(console(node), stdout=log, stderr=subprocess.STDOUT,
                                env=env, cwd=tmp_path, process_group=0)
    ctx = client = None
    try:
        if node == 'sim_lifecycle_node':
            from lifecycle_msgs.msg import Transition
            from lifecycle_msgs.srv import ChangeState
            from rclpy.context import Context
            ctx = Context()
            rclpy.init(context=ctx, domain_id=int(ros_env['ROS_DOMAIN_ID']))
            client = Node('configure_probe', context=ctx)
            cli = client.create_client(ChangeState, '/sim_node/change_state')
            assert cli.wait_for_service(timeout_sec=60.0), 'no change_state service'
            cli.call_async(ChangeState.Request(
                transition=Transition(id=Transition.TRANSITION_CONFIGURE)))
        if when == 'notice':
            deadline = time.monotonic() + 60.0
            while (time.monotonic() < deadline and proc.poll() is None
                   and 'compiling the motor kernels' not in log_path.read_text()):
                time.sleep(0.05)             # (polling the log, with a deadline)
            assert 'compiling the motor kernels (' in log_path.read_text(), \
                log_path.read_text()
        time.sleep(later_s)                  # (when to signal: the point of the test)
        assert 'compiling the motor kernels took' not in log_path.read_text()   # (still in)
        assert proc.poll() is None, log_path.read_text()
        asked = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            pytest.fail(f'{node} still ran 30 s after SIGINT:\n{log_path.read_text()[-3000:]}')
        took = time.monotonic() - asked
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if client is not None:
            client.destroy_node()
        if ctx is not None:
            rclpy.try_shutdown(context=ctx)
    out = {node: (proc.returncode, log_path.read_text())}
    assert_clean(out)
    assert took < 15.0, f'the compile went on {took:.1f} s after the signal'
    assert 'compiling the motor kernels took' not in out[node][1]
    assert 'stopped during the model\'s build (signal)' in out[node][1] or \
        'stopped during the kernels\' compile (signal)' in out[node][1]
