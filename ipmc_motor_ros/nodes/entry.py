"""Console-script entry points of the nodes: the stop flag first, then the node.

``sim_node`` = ``ipmc_motor_ros.nodes.entry:sim_node`` and so on: the signal handlers of
``signals.py`` are in place before the node's module (numpy, numba, rclpy) is imported.
"""

from __future__ import annotations

import importlib
import sys

from ..ros import signals


def _run(module: str) -> int:
    signals.install()
    mod = importlib.import_module(f'ipmc_motor_ros.nodes.{module}')
    code = int(mod.main())
    signals.ignore()                 # a signal now, at the exit, changes nothing either
    return code


def sim_node() -> None:
    """Run sim_node."""
    sys.exit(_run('sim_node'))


def driver_node() -> None:
    """Run driver_node."""
    sys.exit(_run('driver_node'))


def sim_lifecycle_node() -> None:
    """Run sim_lifecycle_node."""
    sys.exit(_run('sim_lifecycle_node'))


def driver_lifecycle_node() -> None:
    """Run driver_lifecycle_node."""
    sys.exit(_run('driver_lifecycle_node'))


def recorder_node() -> None:
    """Run recorder_node."""
    sys.exit(_run('recorder_node'))


def replay_node() -> None:
    """Run replay_node."""
    sys.exit(_run('replay_node'))
