"""Every node: defaults come from its shipped YAML; bad parameters are refused clearly.

The recorder and replay tools exit 2 with one line; the long-running sim and driver nodes
keep running on their shipped defaults and report the problem.
"""

import subprocess
import sys
import time

import pytest
import yaml

from ipmc_motor_ros.model.config import config_dir


def shipped(node):
    with (config_dir() / f'{node}.yaml').open() as fh:
        return yaml.safe_load(fh)[f'/**/{node}']['ros__parameters']


def test_recorder_declares_exactly_the_shipped_parameters(rclpy_context, tmp_path):
    from ipmc_motor_ros.recorder_node import RecorderNode

    node = RecorderNode(context=rclpy_context,
                        cli_args=['--ros-args', '-p', f'output:={tmp_path / "bag"}'])
    try:
        builtin = {'use_sim_time', 'start_type_description_service'}   # rclpy's own
        declared = {n: p.value for n, p in node.get_parameters_by_prefix('').items()
                    if n not in builtin}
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
    ('recorder_node', ['-p', 'compression:=gzip'], "compression: 'gzip' is not one of"),
    ('recorder_node', ['--params-file', '/nonexistent/p.yaml'], "Couldn't parse params file"),
    ('replay_node', ['-p', 'rate:=0.0'], 'rate out of range'),
    ('replay_node', ['-p', 'delay:=abc'], "expecting type 'DOUBLE'"),
    ('replay_node', ['-p', 'bag:=/nonexistent/bag'], 'no such bag'),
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


@pytest.mark.ros
@pytest.mark.parametrize('node, bad', [
    ('sim_node', 'missing'), ('driver_node', 'missing'), ('sim_node', 'not yaml'),
    ('driver_node', 'no ros__parameters')])
def test_unusable_params_file_keeps_the_node_running(node, bad, rclpy_context, ros_env,
                                                       tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ipmc_motor_ros.ros import conversions as conv

    path = tmp_path / 'p.yaml'
    if bad == 'not yaml':
        path.write_text('sim_node: {ros__parameters: [unclosed\n')
    elif bad == 'no ros__parameters':                # valid YAML that rcl refuses
        path.write_text('driver_node:\n  amplitude: 2.0\n')
    proc = subprocess.Popen([sys.executable, '-m', f'ipmc_motor_ros.{node}', '--ros-args',
                             '--params-file', str(path)], env=ros_env, cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    observer = Node('params_file_observer', context=rclpy_context)
    got = []
    observer.create_subscription(DiagnosticArray, '/diagnostics', got.append, 10)
    ex = SingleThreadedExecutor(context=rclpy_context)
    ex.add_node(observer)
    try:
        deadline = time.monotonic() + 60.0
        while not got and time.monotonic() < deadline and proc.poll() is None:
            ex.spin_once(timeout_sec=0.05)
        assert proc.poll() is None, proc.communicate()[0][-2000:]     # still running
        assert got, 'no diagnostics within 60 s'
        status = got[-1].status[0]
        values = {kv.key: kv.value for kv in status.values}
        assert conv.level_of(status) == conv.DIAG_ERROR, status
        assert 'params file refused' in status.message
        assert values['parameters_refused'] == '1'
    finally:
        ex.shutdown()
        observer.destroy_node()
        proc.send_signal(2)
        out = proc.communicate(timeout=20)[0]
    assert proc.returncode == 0, out[-2000:]
    want = 'no such file' if bad == 'missing' else 'not a ROS parameter file ('
    assert f'--params-file {path}: {want}' in out and 'shipped defaults used' in out, out
    assert 'Traceback' not in out



@pytest.mark.ros
def test_params_files_are_judged_by_rcl(tmp_path, ros_env):
    from ipmc_motor_ros.ros.runtime import drop_unusable_params_files

    good = tmp_path / 'good.yaml'
    good.write_text('sim_node:\n  ros__parameters:\n    publish_rate: 50.0\n')
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')                                     # rcl takes an empty file
    bad = tmp_path / 'bad.yaml'
    bad.write_text('sim_node:\n  publish_rate: 50.0\n')      # no ros__parameters
    argv = ['sim_node', '--params-file', str(bad),          # not a ROS argument: kept
            '--ros-args', '--params-file', str(good), '--params-file', str(empty),
            '--params-file', str(bad), '--params-file', str(tmp_path / 'none.yaml'),
            '-p', 'load_torque:=0.0']
    kept, reasons = drop_unusable_params_files(argv)
    assert kept == ['sim_node', '--params-file', str(bad), '--ros-args',
                    '--params-file', str(good), '--params-file', str(empty),
                    '-p', 'load_torque:=0.0']
    assert len(reasons) == 2
    assert reasons[0].startswith(f'--params-file {bad}: not a ROS parameter file (')
    assert 'ros__parameters' in reasons[0] and '.c:' not in reasons[0]
    assert reasons[1].startswith(f'--params-file {tmp_path / "none.yaml"}: no such file')
