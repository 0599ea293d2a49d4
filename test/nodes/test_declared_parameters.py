"""Every node declares the parameters it declared before the settings schema (issue 27).

The record (``data/declared_parameters.json``) was written by ``test/param_table.py`` from
the nodes as they were before the typed settings replaced their hand-written specs; it is
read through rclpy's own ``describe_parameters``, so it holds what a user sees with
``ros2 param describe``: the names, types, defaults, ranges, read-only flags, constraints
and descriptions. A deliberate change of a parameter rewrites it (the script) in the same
commit, where the diff shows it.
"""

import json

import pytest
from param_table import DATA, node_tables

pytestmark = pytest.mark.ros


def test_every_node_declares_the_recorded_parameters(rclpy_context, tmp_path):
    recorded = json.loads(DATA.read_text())
    now = json.loads(json.dumps(node_tables(rclpy_context, tmp_path)))   # (as JSON holds it)
    assert sorted(now) == sorted(recorded)
    for node, table in recorded.items():
        assert sorted(now[node]) == sorted(table), node
        for name, row in table.items():
            assert now[node][name] == row, (node, name)
