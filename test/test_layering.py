"""The layers: model/, settings/, bag/, runs/, studies/, live/ stay ROS-free; foxglove when on.

Only ros/ and the nodes import rclpy; only a live view that is on imports foxglove.

Importing every module of a ROS-free package must not load rclpy or any message package,
and no module of it may name the ROS layer.
"""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / 'ipmc_motor_ros'

CODE = r'''
import importlib, pkgutil, sys
pkg = importlib.import_module(sys.argv[1])
for info in pkgutil.iter_modules(pkg.__path__):
    importlib.import_module(sys.argv[1] + '.' + info.name)
bad = sorted(n for n in sys.modules
             if n.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'ament_index_python')
             or n.split('.')[0].endswith('_msgs') or n.split('.')[0].endswith('_srvs')
             or n.startswith('ipmc_motor_ros.ros'))
print(len([n for n in sys.modules if n.startswith(sys.argv[1] + '.')]))
print(bad)
'''


@pytest.mark.parametrize('package', ['model', 'settings', 'bag', 'runs', 'studies', 'live'])
def test_ros_free_packages_import_no_ros(package):
    out = subprocess.run([sys.executable, '-c', CODE, f'ipmc_motor_ros.{package}'],
                         capture_output=True, text=True, check=True, timeout=120).stdout
    count, bad = out.split('\n')[:2]
    assert int(count) >= 2          # the modules were really imported
    assert bad == '[]', bad


@pytest.mark.parametrize('package', ['model', 'settings', 'bag', 'runs', 'studies', 'live'])
def test_ros_free_packages_never_name_the_ros_layer(package):
    for path in (ROOT / package).rglob('*.py'):
        text = path.read_text()
        for word in ('import rclpy', 'from rclpy', '.ros import', '.ros.', '_msgs.msg'):
            assert word not in text, f'{path.relative_to(ROOT)}: {word}'


OFF = r'''
import sys
import numpy as np
from ipmc_motor_ros.nodes import sim_node, driver_node, recorder_node
from ipmc_motor_ros.cli import main
from ipmc_motor_ros.live import channels, controls
assert main(['motor', '--duration', '0.05']) == 0
import rclpy
rclpy.init()
node = sim_node.SimNode()                  # built with its shipped parameters: live false
node.destroy_node()
rclpy.shutdown()
print([n for n in sys.modules if n.split('.')[0] == 'foxglove'
       or n.startswith('ipmc_motor_ros.live.server') or n.startswith('ipmc_motor_ros.live.scene')])
'''


@pytest.mark.ros
def test_a_live_view_that_is_off_imports_no_foxglove():
    out = subprocess.run([sys.executable, '-c', OFF], capture_output=True, text=True,
                         check=True, timeout=300).stdout
    assert out.strip().splitlines()[-1] == '[]'


LIVE = r'''
import sys
from ipmc_motor_ros.cli import main
assert main(['motor', '--live', '--port', '0', '--duration', '0.2']) == 0
print(sorted(n for n in sys.modules
             if n.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'ament_index_python')
             or n.split('.')[0].endswith('_msgs') or n.startswith('ipmc_motor_ros.ros')))
'''


def test_the_live_view_of_the_model_needs_no_ros():
    out = subprocess.run([sys.executable, '-c', LIVE], capture_output=True, text=True,
                         check=True, timeout=300).stdout
    assert 'live run ended at t = 0.20 s' in out
    assert out.strip().splitlines()[-1] == '[]'


NO_KERNELS = r'''
import importlib, sys
for name in sys.argv[1:]:
    importlib.import_module(name)
from ipmc_motor_ros.model.motor_config import load_motor_config
load_motor_config('paper_stepping')            # (what driver_node reads at configure)
print(sorted(n for n in sys.modules if n.split('.')[0] in ('numba', 'llvmlite', 'skfem')))
'''


def test_no_node_loads_the_kernels_before_it_builds_a_model():
    """driver_node, recorder_node and replay_node read configurations, never step a model.

    numba's import is about a second of a process's start (and the suite starts these nodes
    dozens of times): their imports must not reach the compiled modules. Nor do sim_node's:
    it loads them when it builds its model, after its parameters and file were accepted,
    so that a start refused for one of them is over in half a second.
    """
    out = subprocess.run([sys.executable, '-c', NO_KERNELS]
                         + [f'ipmc_motor_ros.nodes.{n}'
                            for n in ('driver_node', 'recorder_node', 'replay_node',
                                      'sim_node', 'sim_lifecycle_node')],
                         capture_output=True, text=True, check=True, timeout=120).stdout
    assert out.strip().splitlines()[-1] == '[]'


#: Which package of ipmc_motor_ros may import which (read from the code's own imports): the
#: physics at the bottom, then the settings, the bag format and the ROS-free tools, then the
#: ROS layer, the nodes over all of these, the CLI on top.
MAY_IMPORT = {
    'model': set(),
    'bag': {'model'},
    'settings': {'model', 'bag'},
    'studies': {'model'},
    'runs': {'model', 'bag'},
    'live': {'model', 'settings'},
    'ros': {'model', 'settings', 'bag', 'live'},
    'nodes': {'model', 'settings', 'bag', 'runs', 'live', 'ros'},
    'cli': {'model', 'settings', 'bag', 'runs', 'live', 'ros', 'studies'},
}


#: Module-level rules the package map allows but the design does not: (where, what).
FORBIDDEN = (
    ('bag/', 'ipmc_motor_ros.model.identify'),    # a bag's series for a fit: runs/series.py
    ('ros/params.py', 'ipmc_motor_ros.bag'),      # a parameter error is not a bag error
    ('settings/', 'ipmc_motor_ros.ros'),          # (also by the map) the schema is ROS-free
)


def imports_of(root):
    """Return ``[(module path, imported module)]`` of every import under ``root``.

    ``root`` is a package directory named ipmc_motor_ros; relative imports are resolved,
    ``import x`` and ``from x import y`` both count (``from . import y``: the module y), and
    so does ``importlib.import_module('ipmc_motor_ros.x...')`` (an f-string: its fixed
    start).
    """
    import ast
    out = []
    for path in sorted(root.rglob('*.py')):
        rel = path.relative_to(root)
        here = ['ipmc_motor_ros', *rel.parts[:-1]]
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and getattr(node.func, 'attr', getattr(
                    node.func, 'id', '')) == 'import_module' and node.args):
                arg = node.args[0]
                if isinstance(arg, ast.JoinedStr) and arg.values:
                    arg = arg.values[0]
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    out.append((str(rel), arg.value.rstrip('.')))
            elif isinstance(node, ast.Import):
                out += [(str(rel), a.name) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[:len(here) - (node.level - 1)]
                    mods = ([('.'.join([*base, node.module]))] if node.module else
                            ['.'.join([*base, a.name]) for a in node.names])
                else:
                    mods = [node.module or '']
                out += [(str(rel), m) for m in mods]
    return [(where, m) for where, m in out if m.startswith('ipmc_motor_ros')]


def layering_problems(root):
    """Return what breaks the layers under ``root`` (the package map, then FORBIDDEN)."""
    problems = []
    for where, module in imports_of(root):
        package = where.split('/')[0] if '/' in where else ''
        parts = module.split('.')
        target = parts[1] if len(parts) > 1 else ''
        if package and target and target != package and target not in MAY_IMPORT[package]:
            problems.append(f'{where} imports {module}')
        for place, bad in FORBIDDEN:
            if where.startswith(place) and (module == bad or module.startswith(bad + '.')):
                problems.append(f'{where} imports {module} (FORBIDDEN)')
    return problems


def test_the_layering_check_finds_the_leaks_it_names(tmp_path):
    # the three leaks issue 27 found, written into a tree of the check's own
    root = tmp_path / 'ipmc_motor_ros'
    for rel, text in {'bag/series.py': 'from ..model.identify import measurement\n',
                      'ros/params.py': 'from ..bag.errors import BagError\n',
                      'cli/replay.py': 'from ..nodes.replay_node import ReplayNode\n',
                      'ros/entry.py': "importlib.import_module(f'ipmc_motor_ros.nodes.{m}')\n",
                      'settings/x.py': 'import ipmc_motor_ros.ros.qos\n',
                      'model/ok.py': 'from . import limits\n'}.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    found = layering_problems(root)
    assert 'bag/series.py imports ipmc_motor_ros.model.identify (FORBIDDEN)' in found
    assert 'ros/params.py imports ipmc_motor_ros.bag.errors (FORBIDDEN)' in found
    assert 'settings/x.py imports ipmc_motor_ros.ros.qos' in found
    assert 'cli/replay.py imports ipmc_motor_ros.nodes.replay_node' in found
    assert 'ros/entry.py imports ipmc_motor_ros.nodes' in found
    assert not [p for p in found if p.startswith('model/')]


def test_every_module_lives_in_a_layer_and_imports_only_below_it():
    assert sorted(p.name for p in ROOT.glob('*.py')) == ['__init__.py']   # no loose modules
    assert {p.name for p in ROOT.iterdir() if p.is_dir() and p.name != '__pycache__'} == set(
        MAY_IMPORT)
    assert layering_problems(ROOT) == []
