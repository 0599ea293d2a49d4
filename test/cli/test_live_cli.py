"""``ipmc-motor motor --live`` as a user runs it: a process, a client, a signal.

It serves until ``--duration`` or Ctrl-C and ends with its summary (exit 0); a taken
port, an amplitude over the voltage limit or a flag it does not take is one line, exit 2.
"""

import re
import signal
import subprocess
import sys

import pytest
from fox_client import FoxClient
from ros_fixtures import base_env
from websockets.exceptions import ConnectionClosed

from ipmc_motor_ros.live.channels import SCENE_TOPIC

pytestmark = pytest.mark.slow

CLI = [sys.executable, '-m', 'ipmc_motor_ros.cli', 'motor', '--live']


def start(*args, tmp_path):
    proc = subprocess.Popen(CLI + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=base_env(), cwd=tmp_path)
    line = proc.stdout.readline()
    m = re.search(r'ws://127\.0\.0\.1:(\d+)', line)
    assert m, line + proc.stderr.read()
    return proc, int(m[1])


def test_it_serves_until_ctrl_c_and_ends_with_its_summary(tmp_path):
    proc, port = start('--port', '0', '--amplitude', '2.0', tmp_path=tmp_path)
    try:
        c = FoxClient(f'ws://127.0.0.1:{port}')
        c.pump(lambda: SCENE_TOPIC in c.channels)
        c.subscribe('/joint_states', SCENE_TOPIC)
        c.pump(lambda: c.count('/joint_states') > 10 and c.count(SCENE_TOPIC) > 2)
        assert c.get_parameters(['amplitude'], 'a') == {'amplitude': 2.0}
        assert c.set_parameters({'amplitude': 1.5}, 'b') == {'amplitude': 1.5}
        # taken by a held port: one line, exit 2
        taken = subprocess.run(CLI + ['--port', str(port)], capture_output=True, text=True,
                               env=base_env(), cwd=tmp_path, timeout=120)
        assert taken.returncode == 2
        assert f'cannot listen on 127.0.0.1:{port}' in taken.stderr
        assert 'Traceback' not in taken.stderr and len(taken.stderr.splitlines()) == 1
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert 'live run ended at t = ' in out and 'Traceback' not in err
    assert re.search(r'[1-9]\d* state messages and [1-9]\d* scenes sent', out), out
    assert 'live client set amplitude = 1.5' in out
    with pytest.raises(ConnectionClosed):
        c.pump(lambda: False, timeout_s=5)


def test_it_stops_at_its_duration(tmp_path):
    proc, _ = start('--port', '0', '--duration', '1.0', tmp_path=tmp_path)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert 'live run ended at t = 1.00 s' in out


@pytest.mark.parametrize('args, words', [
    (['--csv', 'x.csv'], '--csv is not taken with --live'),
    (['--fault', '1:open'], '--fault is not taken with --live'),
    (['--amplitude', '5.0'], '--amplitude (5.0 V) must be <= max_voltage'),
    (['--load-torque', '1e-3'], 'beyond the'),
    (['--port', '70000'], "'70000' is outside [0, 65535]"),
])
def test_a_bad_start_is_one_line_and_exit_2(args, words, tmp_path):
    out = subprocess.run(CLI + ['--port', '0'] + args, capture_output=True, text=True,
                         env=base_env(), cwd=tmp_path, timeout=120)
    assert out.returncode == 2
    assert words in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr and not out.stdout


def test_without_the_sdk_it_is_one_line_and_exit_2(monkeypatch, capsys):
    """A ROS install's rosdep brings no foxglove-sdk: said, not a traceback."""
    import importlib.util

    from ipmc_motor_ros.cli import main
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, 'find_spec',
                        lambda name, *a: None if name == 'foxglove' else real(name, *a))
    assert main(['motor', '--live', '--port', '0']) == 2
    out, err = capsys.readouterr()
    assert 'foxglove-sdk' in err and len(err.strip().splitlines()) == 1 and not out
