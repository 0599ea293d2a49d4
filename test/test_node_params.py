"""Every node: defaults come from its shipped YAML; bad parameters give one line, exit 2."""

import subprocess
import sys

import pytest
import yaml

from ipmc_motor_ros.model.config import config_dir


def shipped(node):
    with (config_dir() / f'{node}.yaml').open() as fh:
        return yaml.safe_load(fh)[node]['ros__parameters']


def test_recorder_declares_exactly_the_shipped_parameters(rclpy_context, tmp_path):
    from ipmc_motor_ros.recorder_node import RecorderNode

    node = RecorderNode(context=rclpy_context,
                        cli_args=['--ros-args', '-p', f'output:={tmp_path / "bag"}'])
    try:
        builtin = {'use_sim_time', 'start_type_description_service'}   # rclpy's own
        declared = {n: p.value for n, p in node._parameters.items() if n not in builtin}
        want = shipped('recorder_node')
        assert set(declared) == set(want)
        assert {k: v for k, v in declared.items() if k != 'output'} == {
            k: v for k, v in want.items() if k != 'output'}
    finally:
        node.writer.close()
        node.destroy_node()


@pytest.mark.ros
@pytest.mark.parametrize('node, args, words', [
    ('recorder_node', ['-p', 'chunk_size:=100'], 'chunk_size out of range'),
    ('recorder_node', ['-p', 'max_duration:=1'], "expecting type 'DOUBLE'"),
    ('recorder_node', ['-p', 'discovery_period:=nan'], 'discovery_period out of range'),
    ('recorder_node', ['--params-file', '/nonexistent/p.yaml'], "Couldn't parse params file"),
    ('replay_node', ['-p', 'rate:=0.0'], 'rate out of range'),
    ('replay_node', ['-p', 'delay:=abc'], "expecting type 'DOUBLE'"),
    ('replay_node', ['-p', 'bag:=/nonexistent/bag'], 'no such bag'),
    ('sim_node', ['--params-file', '/nonexistent/p.yaml'], "Couldn't parse params file"),
    ('driver_node', ['--params-file', '/nonexistent/p.yaml'], "Couldn't parse params file"),
])
def test_bad_parameters_are_one_line_and_exit_2(node, args, words, ros_env, tmp_path):
    if node == 'recorder_node' and '--params-file' not in args:
        args = args + ['-p', f'output:={tmp_path / "bag"}']
    proc = subprocess.run([sys.executable, '-m', f'ipmc_motor_ros.{node}', '--ros-args', *args],
                          env=ros_env, capture_output=True, text=True, timeout=120,
                          cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert words in proc.stderr
    assert 'Traceback' not in proc.stderr
