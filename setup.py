"""ament_python build script for ipmc_motor_ros.

Runtime dependencies are declared in package.xml (rosdep on a ROS 2 Jazzy system) and
pinned in requirements.txt (a plain venv from PyPI); install_requires deliberately names
none of them so that `colcon build` never pulls PyPI ROS wheels onto a real ROS install.
"""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'ipmc_motor_ros'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml') + glob('config/*.json')),
        ('share/' + PACKAGE + '/config/models', glob('config/models/*.yaml')),
        ('share/' + PACKAGE + '/config/sweeps', glob('config/sweeps/*.yaml')),
        ('share/' + PACKAGE + '/config/ros2_control', glob('config/ros2_control/*.yaml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.py')),
        ('share/' + PACKAGE + '/urdf', glob('urdf/*.xacro')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ipmc_motor_ros maintainers',
    maintainer_email='maintainers@ipmc-motor-ros.invalid',
    description='Simulated IPMC rotary motor as a ROS 2 drive',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'ipmc-motor = ipmc_motor_ros.cli:main',
            'sim_node = ipmc_motor_ros.nodes.entry:sim_node',
            'driver_node = ipmc_motor_ros.nodes.entry:driver_node',
            'sim_lifecycle_node = ipmc_motor_ros.nodes.entry:sim_lifecycle_node',
            'driver_lifecycle_node = ipmc_motor_ros.nodes.entry:driver_lifecycle_node',
            'recorder_node = ipmc_motor_ros.nodes.entry:recorder_node',
            'replay_node = ipmc_motor_ros.nodes.entry:replay_node',
        ],
    },
)
