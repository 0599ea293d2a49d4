"""sim_lifecycle_node: sim_node as a managed (lifecycle) node.

The same node, parameters and topics as ``sim_node``, under the node name ``sim_node``,
brought up by the standard lifecycle services (``lifecycle_msgs``): configure loads the
model and parameters, activate starts it, deactivate stops it (no physics, nothing
published), cleanup and shutdown release its topics, services and timers. See
ros/lifecycle.py and docs/nodes.md. (``sim_node`` is the same class, configuring and
activating itself.)
"""

from __future__ import annotations

import sys

from ..ros.runtime import run_main
from .sim_node import SimNode
from .sim_node import usage as plain_usage


def usage() -> str:
    """Return the ``--help`` text: the plain node's, as a managed node."""
    return ('sim_lifecycle_node: sim_node as a lifecycle node (unconfigured at start; '
            'configure, activate, deactivate, cleanup, shutdown through ~/change_state)\n\n'
            + plain_usage())


def main(args: list[str] | None = None) -> int:
    """Console script entry: ``sim_lifecycle_node [--help] [--ros-args ...]``."""
    return run_main(args, usage, lambda: SimNode(autostart=False), events_executor=True)


if __name__ == '__main__':
    sys.exit(main())
