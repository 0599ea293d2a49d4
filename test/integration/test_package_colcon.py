"""The package builds with colcon and installs what ``ros2 run`` relies on."""

import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXECUTABLES = ('ipmc-motor', 'sim_node', 'driver_node', 'recorder_node', 'replay_node',
               'sim_lifecycle_node', 'driver_lifecycle_node')
NODES = ('sim_node', 'driver_node', 'recorder_node', 'replay_node')
LAUNCH = 'launch/ipmc_motor.launch.py'


def console_scripts():
    text = (ROOT / 'setup.py').read_text()
    return sorted(name for name in EXECUTABLES if f"'{name} = " in text)


def test_package_xml_is_format3_ament_python():
    root = ET.parse(ROOT / 'package.xml').getroot()
    assert root.tag == 'package' and root.get('format') == '3'
    assert root.findtext('name') == 'ipmc_motor_ros'
    assert root.find('export/build_type').text == 'ament_python'
    deps = {e.text for e in root.findall('exec_depend')}
    assert {'rclpy', 'std_msgs', 'sensor_msgs', 'rosgraph_msgs', 'diagnostic_msgs', 'std_srvs',
            'visualization_msgs', 'python3-numpy', 'python3-scipy'} <= deps
    assert 'python3-pytest' in {e.text for e in root.findall('test_depend')}
    cfg = (ROOT / 'setup.cfg').read_text()
    assert '[develop]\nscript_dir=$base/lib/ipmc_motor_ros' in cfg
    assert '[install]\ninstall_scripts=$base/lib/ipmc_motor_ros' in cfg
    assert (ROOT / 'resource' / 'ipmc_motor_ros').is_file()
    assert set(console_scripts()) == set(EXECUTABLES)


@pytest.mark.slow
def test_colcon_build_installs_index_share_and_executables(tmp_path):
    colcon = shutil.which('colcon') or str(Path(sys.executable).parent / 'colcon')
    if not Path(colcon).exists():
        pytest.fail('colcon is not installed (requirements-test.txt installs colcon-core)')
    ws = tmp_path / 'ws'
    src = ws / 'src' / 'ipmc_motor_ros'
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        '.git', '.venv', 'build', 'install', 'log', 'runs', '__pycache__', '*.egg-info',
        '.pytest_cache', '.ruff_cache'))
    env = dict(os.environ)
    proc = subprocess.run([colcon, 'build'], cwd=ws,
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    prefix = ws / 'install' / 'ipmc_motor_ros'
    # what ros2 run / ament_index see, through ament_index_python on the install prefix
    code = ('import sys; from ament_index_python.packages import get_package_prefix, '
            'get_package_share_directory, get_resource; '
            'print(get_package_prefix("ipmc_motor_ros")); '
            'print(get_package_share_directory("ipmc_motor_ros")); '
            'print(get_resource("packages", "ipmc_motor_ros")[1])')
    env['AMENT_PREFIX_PATH'] = f'{prefix}{os.pathsep}{env.get("AMENT_PREFIX_PATH", "")}'
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         check=True, timeout=60).stdout.split('\n')
    assert Path(out[0]) == prefix
    share = Path(out[1])
    assert (share / 'package.xml').is_file()
    # by name: the node parameter files, the launch file and every model YAML in the repo,
    # each a byte-for-byte copy of its source
    models = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / 'config' / 'models').glob(
        '*.yaml'))
    assert {'config/models/actuator.yaml', 'config/models/mechanics.yaml',
            'config/models/paper_stepping.yaml', 'config/models/paper_literal.yaml'} <= set(
        models)
    wanted = ([f'config/{node}.yaml' for node in NODES] + models + [LAUNCH]
              + ['urdf/ipmc_motor.urdf.xacro'])
    missing = [rel for rel in wanted if not (share / rel).is_file()]
    assert not missing, f'not installed under {share}: {missing}'
    for rel in wanted:
        assert (share / rel).read_bytes() == (ROOT / rel).read_bytes(), rel
    site = next((prefix / 'lib').glob('python3*/site-packages'))
    env['PYTHONPATH'] = f'{site}{os.pathsep}{env.get("PYTHONPATH", "")}'
    for name in console_scripts():
        exe = prefix / 'lib' / 'ipmc_motor_ros' / name
        assert exe.is_file() and os.access(exe, os.X_OK), exe
        run = subprocess.run([str(exe), '--help'], env=env, capture_output=True, text=True,
                             timeout=120, cwd=tmp_path)
        assert run.returncode == 0, (name, run.stdout[-1000:], run.stderr[-2000:])
        assert 'usage' in (run.stdout + run.stderr).lower(), name
    # the installed package finds its YAML through the share directory, not the source tree
    code = ('from ipmc_motor_ros.model.config import config_dir; print(config_dir())')
    got = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, check=True, timeout=60, cwd=tmp_path).stdout.strip()
    assert Path(got) == share / 'config'
