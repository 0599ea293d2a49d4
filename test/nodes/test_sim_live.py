"""sim_node's live view: the node in its own process, a Foxglove protocol client on it.

The client (fox_client.py) decodes every channel, reads the node's parameters, changes
them through the node's own parameter checks, pauses and resumes the physics, and sees
the server go with the node at SIGINT.
"""

import re
import signal
import subprocess
import sys
import time

import pytest
from fox_client import FoxClient
from websockets.exceptions import ConnectionClosed

from ipmc_motor_ros.live.channels import CHANNELS, SCENE_TOPIC

pytestmark = [pytest.mark.ros, pytest.mark.slow]

TOPICS = sorted(CHANNELS) + [SCENE_TOPIC]


def wait_for_line(path, pattern, proc, timeout_s=180.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = re.search(pattern, path.read_text())
        if m:
            return m
        assert proc.poll() is None, path.read_text()
        time.sleep(0.05)
    raise AssertionError(f'no {pattern!r} in {path.read_text()}')


@pytest.fixture
def live_sim(ros_env, tmp_path):
    log_path = tmp_path / 'sim_node.log'
    with open(log_path, 'w') as log:
        proc = subprocess.Popen(
            [sys.executable, '-m', 'ipmc_motor_ros.nodes.sim_node', '--ros-args',
             '-p', 'live:=true', '-p', 'live_port:=0', '-p', 'visualization_rate:=0.0'],
            stdout=log, stderr=subprocess.STDOUT, env=ros_env, cwd=tmp_path)
    try:
        port = int(wait_for_line(log_path, r'live view on ws://127\.0\.0\.1:(\d+)', proc)[1])
        yield proc, port, log_path
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


def test_sim_node_serves_its_state_and_takes_changes_through_its_parameters(live_sim):
    proc, port, log_path = live_sim
    c = FoxClient(f'ws://127.0.0.1:{port}')
    c.pump(lambda: all(t in c.channels for t in TOPICS))
    c.subscribe(*TOPICS)
    c.pump(lambda: all(c.count(t) >= 2 for t in TOPICS), timeout_s=20)
    assert c.received['/joint_states'][-1]['name'] == ['rotor_joint']
    assert c.received['/actuator_states'][-1]['name'] == [f'ipmc_{k}' for k in range(1, 5)]
    values = c.get_parameters([], 'all')
    assert values['live'] is True and values['paused'] is False
    assert values['model_config'] == 'paper_stepping' and 'load_torque' in values
    assert values['model.actuator.constants.electrode_resistance_ohm'] == 15.0   # read-only
    # taken by the node (its log says so), refused by its checks with their reasons
    assert c.set_parameters({'load_torque': 1e-9}, 'load') == {'load_torque': 1e-9}
    wait_for_line(log_path, r'parameters set: load_torque=1e-09', proc, 10)
    assert c.set_parameters({'load_torque': 1.0}, 'heavy') == {'load_torque': 1e-9}
    # (rclpy's own refusal: the node's range is +- the blocking torque)
    c.pump(lambda: any('load_torque out of range' in s['message'] for s in c.statuses))
    c.set_parameters({'physics_rate': 1e9}, 'fast')
    c.pump(lambda: any('physics_rate' in s['message'] and 'out of range' in s['message']
                       for s in c.statuses))
    c.set_parameters({'live_port': 1}, 'ro')
    c.pump(lambda: any('live_port is read-only' in s['message'] for s in c.statuses))
    # the drive is driver_node's: without one, a drive change is refused, saying so
    c.set_parameters({'amplitude': 1.5}, 'nodrv')
    c.pump(lambda: any('no driver_node' in s['message'] for s in c.statuses))
    # all or none: a pause asked with a refused load is not taken either
    c.set_parameters({'paused': True, 'load_torque': 1.0}, 'mixed')
    c.pump(lambda: sum('load_torque out of range' in s['message'] for s in c.statuses) >= 2)
    assert c.get_parameters(['paused'], 'p?') == {'paused': False}
    # paused: no state published; resumed: it comes again
    c.set_parameters({'paused': True}, 'pause')
    wait_for_line(log_path, r'live client set paused = True', proc, 10)
    n = c.count('/joint_states')
    end = time.monotonic() + 0.5
    c.pump(lambda: time.monotonic() > end)
    assert c.count('/joint_states') <= n + 1          # (one in flight at most)
    stamp = c.received['/joint_states'][-1]['header']['stamp']
    c.set_parameters({'paused': False}, 'resume')
    c.pump(lambda: c.received['/joint_states'][-1]['header']['stamp'] != stamp)
    # the server ends with the node
    proc.send_signal(signal.SIGINT)
    assert proc.wait(30) == 0, log_path.read_text()
    with pytest.raises(ConnectionClosed):
        c.pump(lambda: False, timeout_s=5)
    text = log_path.read_text()
    assert 'Traceback' not in text, text


def test_a_taken_live_port_is_one_line_and_exit_2(live_sim, ros_env, tmp_path):
    proc, port, log_path = live_sim
    out = subprocess.run(
        [sys.executable, '-m', 'ipmc_motor_ros.nodes.sim_node', '--ros-args',
         '-p', 'live:=true', '-p', f'live_port:={port}'],
        capture_output=True, text=True, env=ros_env, cwd=tmp_path, timeout=60)
    assert out.returncode == 2
    assert f'cannot listen on 127.0.0.1:{port}' in out.stderr
    assert len(out.stderr.splitlines()) == 1 and 'Traceback' not in out.stderr + out.stdout
    # the first one, a namesake, runs on: the second one's build (over a second, beyond
    # MARK_WAIT_S) ran under its start mark, so the first never took it for a foreign node
    # and stopped itself (it did, before the mark was made ahead of the build)
    assert proc.poll() is None, log_path.read_text()[-2000:]
    assert 'runs in this ROS domain' not in log_path.read_text()


def test_the_drive_changes_reach_driver_node_and_the_motor_follows(live_sim, ros_env, tmp_path):
    proc, port, log_path = live_sim
    drv_log = tmp_path / 'driver_node.log'
    with open(drv_log, 'w') as log:
        drv = subprocess.Popen([sys.executable, '-m', 'ipmc_motor_ros.nodes.driver_node'],
                               stdout=log, stderr=subprocess.STDOUT, env=ros_env,
                               cwd=tmp_path)
    try:
        c = FoxClient(f'ws://127.0.0.1:{port}')
        c.pump(lambda: '/actuator_voltages' in c.channels)
        c.subscribe('/actuator_voltages')

        def amplitude():
            return c.get_parameters(['amplitude'], f'a{time.monotonic_ns()}').get('amplitude')
        deadline = time.monotonic() + 60
        while amplitude() != 1.0:                      # the driver's, once it is up
            assert time.monotonic() < deadline and drv.poll() is None, drv_log.read_text()
            c.pump(lambda: True)
        assert c.set_parameters({'amplitude': 1.5}, 'a15') is not None
        wait_for_line(drv_log, r'parameters set: amplitude=1.5', drv, 20)
        deadline = time.monotonic() + 20                 # the driver's answer, then shown
        while amplitude() != 1.5:
            assert time.monotonic() < deadline, c.statuses[-3:]
        c.pump(lambda: any(abs(x) > 1.05 for m in c.received.get('/actuator_voltages', [])
                           for x in m['data']), timeout_s=30)  # the waveform's new peak
        # all or none: an amplitude over the driver's max_voltage refuses the load too
        c.set_parameters({'amplitude': 3.0, 'load_torque': 1e-9}, 'over')
        c.pump(lambda: any('must be <= max_voltage' in s['message'] for s in c.statuses))
        assert c.get_parameters(['load_torque'], 'l?') == {'load_torque': 0.0}
        c.set_parameters({'amplitude': 1e3}, 'big')     # the spec's range, before sending
        c.pump(lambda: any('amplitude' in s['message'] and 'out of range' in s['message']
                           for s in c.statuses))
        c.set_parameters({'enabled': False}, 'off')
        c.pump(lambda: c.count('/actuator_voltages') > 0
               and not any(c.received['/actuator_voltages'][-1]['data']), timeout_s=20)
        c.set_parameters({'enabled': True}, 'on')
        c.pump(lambda: any(c.received['/actuator_voltages'][-1]['data']), timeout_s=20)
    finally:
        drv.send_signal(signal.SIGINT)
        drv.wait(30)
