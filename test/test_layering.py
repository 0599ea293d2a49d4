"""model/ stays ROS-free: importing it must not load rclpy or any message package."""

import subprocess
import sys

CODE = r'''
import importlib, pkgutil, sys
import ipmc_motor_ros.model as m
for info in pkgutil.iter_modules(m.__path__):
    importlib.import_module('ipmc_motor_ros.model.' + info.name)
bad = sorted(n for n in sys.modules
             if n.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'ament_index_python')
             or n.split('.')[0].endswith('_msgs') or n.split('.')[0].endswith('_srvs'))
print(len([n for n in sys.modules if n.startswith('ipmc_motor_ros.model.')]))
print(bad)
'''


def test_model_imports_no_ros():
    out = subprocess.run([sys.executable, '-c', CODE], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split('\n')
    assert int(out[0]) >= 3          # the model modules were really imported
    assert out[1] == '[]', out[1]
