"""driver_lifecycle_node: driver_node as a managed (lifecycle) node.

The same node, parameters and topics as ``driver_node``, under the node name ``driver_node``,
brought up by the standard lifecycle services (``lifecycle_msgs``): configure loads the
model and parameters, activate starts it, deactivate stops it (0 V once, then nothing
published), cleanup and shutdown release its topics, services and timers. See
ros/lifecycle.py and docs/nodes.md. (``driver_node`` is the same class, configuring and
activating itself.)
"""

from __future__ import annotations

import sys

from ..ros.runtime import run_main
from .driver_node import DriverNode
from .driver_node import usage as plain_usage


def usage() -> str:
    """Return the ``--help`` text: the plain node's, as a managed node."""
    return ('driver_lifecycle_node: driver_node as a lifecycle node (unconfigured at start; '
            'configure, activate, deactivate, cleanup, shutdown through ~/change_state)\n\n'
            + plain_usage())


def main(args: list[str] | None = None) -> int:
    """Console script entry: ``driver_lifecycle_node [--help] [--ros-args ...]``."""
    return run_main(args, usage, lambda: DriverNode(autostart=False))


if __name__ == '__main__':
    sys.exit(main())
