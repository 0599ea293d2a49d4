"""Every node: defaults come from its shipped YAML; bad parameters are refused clearly.

Every node refuses a bad start as an rcl node does: exit 2 with one line naming the
problem (a bad override, a params file rcl cannot read, a model that does not load, a
duplicate name); an unknown override or a params file with nothing for the node: a warning.
"""

import re
import subprocess
import sys
import time

import pytest
import yaml

from ipmc_motor_ros.model.config import config_dir
from ipmc_motor_ros.ros.runtime import DUPLICATE_WINDOW_S


def shipped(node):
    with (config_dir() / f'{node}.yaml').open() as fh:
        return yaml.safe_load(fh)[f'/**/{node}']['ros__parameters']


def test_recorder_declares_exactly_the_shipped_parameters(rclpy_context, tmp_path):
    from ipmc_motor_ros.nodes.recorder_node import RecorderNode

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


#: Bad parameters, each refused naming it. The process test runs one of each kind per node
#: (a range, a choice, a missing file, rcl's own parse of a --params-file): the exit status
#: and the one line are the process's; the in-process test runs the other 8, quickly.
BAD = [
    ('recorder_node', ['-p', 'chunk_size:=100'], 'chunk_size out of range'),
    ('recorder_node', ['-p', 'max_duration:=1'], "expecting type 'DOUBLE'"),
    ('recorder_node', ['-p', 'discovery_period:=nan'], 'discovery_period out of range'),
    ('recorder_node', ['-p', 'compression:=gzip'], "compression: 'gzip' is not one of"),
    ('recorder_node', ['--params-file', '/nonexistent/p.yaml'], "Couldn't parse params file"),
    ('replay_node', ['-p', 'rate:=0.0'], 'rate out of range'),
    ('replay_node', ['-p', 'delay:=abc'], "expecting type 'DOUBLE'"),
    ('replay_node', ['-p', 'bag:=/nonexistent/bag'], 'no such bag'),
    ('sim_node', ['-p', 'real_time_factor:=1e9'], 'real_time_factor: 1000000000.0 out of'),
    ('sim_node', ['-p', 'model_config:=/no/motor.yaml'], "model_config '/no/motor.yaml'"),
    ('sim_node', ['-p', 'load_torque:=0.5'], 'load_torque 0.5 N m is beyond'),
    ('sim_node', ['--params-file', '/nonexistent/p.yaml'], 'no such file'),
    ('driver_node', ['-p', 'kp:=-1.0'], 'kp: -1.0 out of range'),
    ('driver_node', ['-p', 'mode:=fast'], "mode: 'fast' is not one of"),
]
IN_A_PROCESS = (0, 4, 7, 9, 11, 13)


@pytest.mark.ros
@pytest.mark.parametrize('node, args, words', [BAD[k] for k in IN_A_PROCESS])
def test_bad_parameters_are_one_line_and_exit_2(node, args, words, ros_env, tmp_path):
    if node == 'recorder_node' and '--params-file' not in args:
        args = args + ['-p', f'output:={tmp_path / "bag"}']
    proc = subprocess.run([sys.executable, '-m', f'ipmc_motor_ros.nodes.{node}', '--ros-args',
                           *args],
                          env=ros_env, capture_output=True, text=True, timeout=120,
                          cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert words in proc.stderr
    assert 'Traceback' not in proc.stderr


@pytest.mark.ros
@pytest.mark.parametrize('node, bad', [
    ('sim_node', 'missing'), ('driver_node', 'missing'), ('sim_node', 'not yaml'),
    ('driver_node', 'no ros__parameters'), ('sim_node', 'wrong type')])
def test_an_unusable_params_file_stops_the_start(node, bad, ros_env, tmp_path):
    path = tmp_path / 'p.yaml'
    if bad == 'not yaml':
        path.write_text('sim_node: {ros__parameters: [unclosed\n')
    elif bad == 'no ros__parameters':                # valid YAML that rcl refuses
        path.write_text('driver_node:\n  amplitude: 2.0\n')
    elif bad == 'wrong type':                        # rcl takes it; the node cannot
        path.write_text('/**/sim_node:\n  ros__parameters:\n    publish_rate: fast\n')
    proc = subprocess.run([sys.executable, '-m', f'ipmc_motor_ros.nodes.{node}', '--ros-args',
                           '--params-file', str(path)], env=ros_env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), proc.stderr
    want = {'missing': f'--params-file {path}: no such file',
            'not yaml': f'--params-file {path}: not a ROS parameter file (',
            'no ros__parameters': f'--params-file {path}: not a ROS parameter file (',
            'wrong type': "publish_rate: expected a double, got 'fast'"}[bad]
    assert want in lines[0], lines[0]


@pytest.mark.ros
def test_unknown_overrides_and_files_for_other_nodes_are_named(rclpy_context, ros_env,
                                                              tmp_path):
    # both are ignored by rclpy without a word: here a warning names each, and it runs
    other = tmp_path / 'other.yaml'
    other.write_text('/motor2/sim_node:\n  ros__parameters:\n    publish_rate: 50.0\n')
    proc = subprocess.Popen(
        [sys.executable, '-m', 'ipmc_motor_ros.nodes.sim_node', '--ros-args', '-p',
         'publsh_rate:=5.0', '--params-file', str(other), '-p', 'visualization_rate:=0.0'],
        env=ros_env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not any('has no section for' in x for x in lines):
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
        assert proc.poll() is None, ''.join(lines)[-2000:]      # running
    finally:
        proc.send_signal(2)
        rest = proc.communicate(timeout=30)[0]
    out = ''.join(lines) + rest
    assert "unknown parameter override(s) ['publsh_rate']" in out, out[-2000:]
    assert f'--params-file {other} has no section for /sim_node' in out
    assert proc.returncode == 0 and 'Traceback' not in out


@pytest.mark.ros
@pytest.mark.parametrize('node, args', [
    ('recorder_node', ['-p', 'chunk_size:=100', '-p', 'outptu:=/tmp/x']),
    ('replay_node', ['-p', 'bag:=/nonexistent/bag', '-p', 'outptu:=/tmp/x']),
])
def test_the_bag_tools_name_an_unknown_override_too(node, args, ros_env, tmp_path):
    # (then stop on the bad value beside it: the warning comes first)
    proc = subprocess.run([sys.executable, '-m', f'ipmc_motor_ros.nodes.{node}', '--ros-args']
                          + args, env=ros_env, cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "unknown parameter override(s) ['outptu']" in proc.stderr, proc.stderr[-2000:]


#: A node of the same name that is not one of ours (no start mark), in its own process.
FOREIGN = (
    'import sys, rclpy\n'
    'from rclpy.executors import ExternalShutdownException\n'
    'rclpy.init()\n'
    'node = rclpy.create_node("driver_node")\n'
    'print("up", flush=True)\n'
    'try:\n'
    '    rclpy.spin(node)\n'
    'except (KeyboardInterrupt, ExternalShutdownException):\n'
    '    pass\n')


@pytest.mark.ros
def test_a_second_node_of_the_same_name_does_not_start(rclpy_context, ros_env, tmp_path):
    from rclpy.node import Node
    probe = Node('graph_probe', context=rclpy_context)
    first = subprocess.Popen([sys.executable, '-c', FOREIGN], env=ros_env, cwd=tmp_path,
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and ('driver_node', '/') not in \
                probe.get_node_names_and_namespaces():
            time.sleep(0.05)                          # (polling the graph, with a deadline)
        assert first.poll() is None, first.stdout.read()
        proc = subprocess.run([sys.executable, '-m', 'ipmc_motor_ros.nodes.driver_node'],
                              env=ros_env, cwd=tmp_path, capture_output=True, text=True,
                              timeout=120)
    finally:
        first.send_signal(2)
        first.communicate(timeout=30)
        probe.destroy_node()
    assert proc.returncode == 2, proc.stderr[-2000:]
    errors = [x for x in proc.stderr.splitlines() if not x.startswith('[INFO]')]
    # one line, saying what is known of the running one (a plain rclpy node: no start mark)
    assert errors == ['error: another node named /driver_node runs in this ROS domain (without '
                      "the start mark of this package's nodes); give this one another name "
                      '(-r __node:=NAME) or namespace (-r __ns:=/NS)'], proc.stderr
    assert 'published 0 V' not in proc.stdout + proc.stderr    # a refused node sends nothing


@pytest.mark.ros
def test_of_two_namesakes_started_together_the_older_runs(ros_env, tmp_path):
    # each marks its start in the graph: the younger stops, never both (before the marks:
    # both in 1 start of 8; one trial here: run it again by hand for more)
    for trial in range(1):
        procs = [subprocess.Popen([sys.executable, '-m', 'ipmc_motor_ros.nodes.driver_node'],
                                  env=ros_env, cwd=tmp_path, stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, text=True) for _ in range(2)]
        try:
            deadline = time.monotonic() + 90.0
            while time.monotonic() < deadline and all(p.poll() is None for p in procs):
                time.sleep(0.05)                  # (polling the processes, with a deadline)
            gone = [k for k, p in enumerate(procs) if p.poll() is not None]
            assert len(gone) == 1, f'trial {trial}: {len(gone)} of 2 stopped'
            time.sleep(DUPLICATE_WINDOW_S)        # (past the survivor's window)
            assert sum(p.poll() is None for p in procs) == 1, f'trial {trial}'
        finally:
            for p in procs:
                if p.poll() is None:
                    p.send_signal(2)
            outs = [p.communicate(timeout=30)[0] for p in procs]
        assert procs[gone[0]].returncode == 2 and 'runs in this ROS domain' in outs[gone[0]]
        # the refused one names the survivor: its process, started first (or, should a
        # loaded host delay the survivor's mark past MARK_WAIT_S, says it saw none)
        m = re.search(r'\(process (\d+) on its host, started ([\d.]+) s before this one\)',
                      outs[gone[0]])
        assert (m and int(m[1]) == procs[1 - gone[0]].pid and float(m[2]) >= 0.0
                or 'without the start mark' in outs[gone[0]]), outs[gone[0]]
        assert procs[1 - gone[0]].returncode == 0, outs[1 - gone[0]][-2000:]


@pytest.mark.ros
@pytest.mark.parametrize('autostart', [True, False], ids=['sim_node', 'sim_lifecycle_node'])
def test_a_node_is_marked_in_the_graph_before_its_build(rclpy_context, monkeypatch,
                                                       autostart):
    # sim_node's build takes over a second (MARK_WAIT_S): a namesake that saw it unmarked
    # all that time took it for a foreign node and stopped itself, the older of the two
    from rclpy.lifecycle import State

    from ipmc_motor_ros.nodes import sim_node
    from ipmc_motor_ros.ros.runtime import MARK_PREFIX, watch_of
    marks_at_build = []
    build = sim_node.SimNode._build

    def observed(self):
        marks_at_build.append([p.topic_name for p in self.publishers
                               if p.topic_name.startswith(MARK_PREFIX)])
        build(self)
    monkeypatch.setattr(sim_node.SimNode, '_build', observed)
    node = sim_node.SimNode(context=rclpy_context, autostart=autostart)
    try:
        if not autostart:
            assert marks_at_build == []                     # (built at configure)
            assert node.on_configure(State(1, 'unconfigured')).name == 'SUCCESS'
        mark = watch_of(node).mark                          # the one spin_node looks with
        assert marks_at_build == [[mark]]
        assert mark.startswith(f'{MARK_PREFIX}sim_node/t')
    finally:
        node.destroy_node()


@pytest.mark.ros
def test_a_running_node_warns_when_a_namesake_joins(rclpy_context):
    # one that stays (ours refuse to start beside a running one; another's may not): the
    # watch of a node past its window, on the real graph, with the node's logger recorded
    # (the run loop's calls to the watch: test_a_second_node_of_the_same_name_does_not_start)
    from rclpy.node import Node

    from ipmc_motor_ros.ros.runtime import DuplicateWatch

    class Logged(Node):
        def __init__(self, name):
            super().__init__(name, namespace='/namesake_test', context=rclpy_context)
            self.warnings = []

        def get_logger(self):
            log = super().get_logger()
            outer = self

            class Recorder:
                def warn(self, text):
                    outer.warnings.append(text)
                    log.warn(text)
            return Recorder()

    first = Logged('driver_node')
    # started a window ago: an arriving namesake is a warning, not a refusal
    watch = DuplicateWatch(first, time.monotonic() - DUPLICATE_WINDOW_S - 1.0)

    def look():                             # (when due: time jumps to the next look)
        watch.look(max(time.monotonic(), watch.next_s))
    namesake = None
    try:
        for _ in range(3):                  # alone: nothing to say
            look()
        assert first.warnings == []
        namesake = Node('driver_node', namespace='/namesake_test', context=rclpy_context)
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline and not first.warnings:
            look()                          # (no refusal: StartupError would end the test)
            time.sleep(0.05)                # (the graph's discovery, with a deadline)
        for _ in range(5):                  # once while it stays
            look()
        assert first.warnings == [
            'another node named /namesake_test/driver_node joined this ROS domain: both now '
            'take its topics, services and set_parameters calls (one of ours refuses to '
            'start beside a running one; this one runs on)']
    finally:
        if namesake is not None:
            namesake.destroy_node()
        first.destroy_node()


@pytest.mark.ros
def test_params_files_are_judged_by_rcl(tmp_path, ros_env):
    from ipmc_motor_ros.ros.runtime import params_file_problems

    good = tmp_path / 'good.yaml'
    good.write_text('sim_node:\n  ros__parameters:\n    publish_rate: 50.0\n')
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')                                     # rcl takes an empty file
    bad = tmp_path / 'bad.yaml'
    bad.write_text('sim_node:\n  publish_rate: 50.0\n')      # no ros__parameters
    argv = ['sim_node', '--params-file', str(bad),          # not a ROS argument: not judged
            '--ros-args', '--params-file', str(good), '--params-file', str(empty),
            '--params-file', str(bad), '--params-file', str(tmp_path / 'none.yaml'),
            '-p', 'load_torque:=0.0']
    reasons = params_file_problems(argv)
    assert len(reasons) == 2
    assert reasons[0].startswith(f'--params-file {bad}: not a ROS parameter file (')
    assert 'ros__parameters' in reasons[0] and '.c:' not in reasons[0]
    assert reasons[1].startswith(f'--params-file {tmp_path / "none.yaml"}: no such file')


@pytest.mark.ros
@pytest.mark.parametrize('node, args, words', [
    ('sim_node', ['-p', 'model_config:=/nonexistent/motor.yaml'],
     "model_config '/nonexistent/motor.yaml'"),
    ('sim_node', ['-p', 'real_time_factor:=-2.0'], 'real_time_factor: -2.0 out of range'),
    ('sim_node', ['-p', 'publish_rate:=30.0'], 'must be an integer multiple of publish_rate'),
    ('sim_node', ['-p', 'load_torque:=1e-3'], 'beyond the 1.44e-05 N m all strips'),
    ('sim_node', ['-p', 'actuator_names:=[a, b, c]'], 'actuator_names has 3 entries'),
    ('driver_node', ['-p', 'model_config:=/no/such/motor.yaml'],
     "model_config '/no/such/motor.yaml'"),
    ('driver_node', ['-p', 'kp:=-1.0'], 'kp: -1.0 out of range'),
    ('driver_node', ['-p', 'amplitude:=3.0'], 'amplitude (3.0 V) must be <= max_voltage'),
])
def test_a_bad_start_is_refused_naming_it(rclpy_context, node, args, words):
    # as rcl nodes refuse a bad argument: the node is not built (spin_node exits 2)
    import importlib
    import re

    from ipmc_motor_ros.ros.params import StartupError
    mod = importlib.import_module(f'ipmc_motor_ros.nodes.{node}')
    cls = mod.SimNode if node == 'sim_node' else mod.DriverNode
    with pytest.raises(StartupError, match=re.escape(words)):
        cls(context=rclpy_context, cli_args=['--ros-args', *args])


@pytest.mark.ros
def test_a_model_that_loads_but_cannot_start_is_refused_naming_it(rclpy_context, tmp_path):
    # a 3 deg tilt: the file is valid, but at rest its strips reach into the rotor; the
    # node refuses it once its parameters are judged, when it builds the model
    from motor_yaml import motor_yaml

    from ipmc_motor_ros.nodes.sim_node import SimNode
    from ipmc_motor_ros.ros.params import StartupError
    path = motor_yaml(tmp_path / 'tilted.yaml',
                      lambda d: d['stator'].__setitem__('tilt_deg', 3.0))
    with pytest.raises(StartupError, match=rf"^model_config '{path}': paper_stepping: at "
                                           r'rest the strips reach [\d.]+ um into the rotor'):
        SimNode(context=rclpy_context, cli_args=['--ros-args', '-p', f'model_config:={path}'])


@pytest.mark.ros
@pytest.mark.parametrize('node, args, words', [
    b for k, b in enumerate(BAD) if k not in IN_A_PROCESS])
def test_every_bad_parameter_is_refused_in_the_nodes_words(rclpy_context, node, args, words,
                                                          tmp_path):
    # what main() prints as its one line: the exception the node's construction raises
    import importlib

    from rclpy.exceptions import ParameterException

    from ipmc_motor_ros.bag.errors import BagError
    from ipmc_motor_ros.ros.params import StartupError
    mod = importlib.import_module(f'ipmc_motor_ros.nodes.{node}')
    cls = {'sim_node': 'SimNode', 'driver_node': 'DriverNode', 'recorder_node': 'RecorderNode',
           'replay_node': 'ReplayNode'}[node]
    if node == 'recorder_node':
        args = args + ['-p', f'output:={tmp_path / "bag"}']
    with pytest.raises((StartupError, ParameterException, BagError)) as refused:
        getattr(mod, cls)(context=rclpy_context, cli_args=['--ros-args', *args])
    assert words in str(refused.value)


def test_a_live_view_without_the_sdk_is_refused_naming_it(rclpy_context, monkeypatch):
    import importlib.util

    from ipmc_motor_ros.nodes import sim_node
    from ipmc_motor_ros.ros.params import StartupError
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, 'find_spec',
                        lambda name, *a: None if name == 'foxglove' else real(name, *a))
    with pytest.raises(StartupError, match='live: the live view needs the foxglove-sdk'):
        sim_node.SimNode(context=rclpy_context, cli_args=['--ros-args', '-p', 'live:=true'])
