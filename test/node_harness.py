"""In-process node harness shared by the sim and driver node tests.

The node under test and a probe node spin on one single-threaded executor of the test's
rclpy Context; every wait has a deadline.
"""

from __future__ import annotations

import time
from typing import Any


class NodeHarness:
    """A node under test plus a probe node on one executor; waits with deadlines."""

    def __init__(self, ctx: Any, node: Any, namespace: str | None = None) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        self.ctx = ctx
        self.node = node
        self.probe = Node('probe', context=ctx, namespace=namespace)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(node)
        self.ex.add_node(self.probe)

    def until(self, pred: Any, timeout: float = 10.0, what: str = 'condition') -> None:
        """Spin until ``pred()`` holds; fail after ``timeout`` s naming ``what``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.ex.spin_once(timeout_sec=0.02)
            if pred():
                return
        raise AssertionError(f'timed out after {timeout} s waiting for {what}')

    def next_diag(self, received: list) -> tuple[int, str, dict[str, str]]:
        """Wait for a fresh /diagnostics message in ``received``; (level, message, values)."""
        from ipmc_motor_ros.ros import conversions as conv

        received.clear()
        self.until(lambda: received, 5.0, 'diagnostics')
        st = received[-1].status[0]
        return conv.level_of(st), st.message, {kv.key: kv.value for kv in st.values}

    def close(self) -> None:
        """Stop the executor and destroy both nodes."""
        self.ex.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
