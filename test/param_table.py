"""Every node's declared parameters as a table: the record the settings refactor keeps.

``declared_table(node)`` reads what a constructed node declared (through rclpy's own
``describe_parameters``, not the package's specs): per parameter its type, default value,
read-only flag, ranges, constraints and description. ``node_tables(ctx, tmp)`` builds each
node of the package in-process with the shipped defaults (the lifecycle variants
configured) and returns the tables by node. ``python test/param_table.py`` writes them to
``test/nodes/data/declared_parameters.json``; ``test_declared_parameters`` compares.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

DATA = Path(__file__).parent / 'nodes' / 'data' / 'declared_parameters.json'
#: Parameters rclpy declares itself.
RCLPY_OWN = {'use_sim_time', 'start_type_description_service'}
#: Values that depend on the run, not on the code: kept out of the comparison.
RUN_DEPENDENT = {('recorder_node', 'output'), ('replay_node', 'bag')}


def _num(x: float) -> Any:
    return x if math.isfinite(x) else repr(x)


def declared_table(node: Any, label: str) -> dict[str, Any]:
    """Return ``{name: {type, value, read_only, range, constraints, description}}``."""
    names = sorted(n for n in node._parameters if n not in RCLPY_OWN)
    out: dict[str, Any] = {}
    for d, p in zip(node.describe_parameters(names), node.get_parameters(names)):
        v = p.value
        if not isinstance(v, (str, bool, int, float)) and v is not None:
            v = list(v)
        row = {
            'type': int(d.type),
            'value': None if (label, d.name) in RUN_DEPENDENT else v,
            'read_only': bool(d.read_only),
            'float_range': [[_num(r.from_value), _num(r.to_value), r.step]
                            for r in d.floating_point_range],
            'integer_range': [[r.from_value, r.to_value, r.step] for r in d.integer_range],
            'constraints': d.additional_constraints,
            'description': d.description,
        }
        out[d.name] = row
    return out


def node_tables(ctx: Any, tmp: Path) -> dict[str, Any]:
    """Build every node with its shipped defaults; return ``{label: table}``."""
    from rclpy.lifecycle import State

    from ipmc_motor_ros.bag.writer import BagWriter
    from ipmc_motor_ros.nodes import driver_node, recorder_node, replay_node, sim_node

    bag = tmp / 'tiny'
    with BagWriter(bag) as w:                          # a bag for replay_node to open
        from ros_fixtures import JS, cdr, joint_state
        topic = w.add_topic('/joint_states', JS)
        w.write(topic, cdr(joint_state(1, ['rotor_joint'], [0.0], [0.0], [0.0]), JS), 1, 1)
    tables = {}
    made = [
        ('sim_node', lambda: sim_node.SimNode(context=ctx)),
        ('driver_node', lambda: driver_node.DriverNode(context=ctx)),
        ('recorder_node', lambda: recorder_node.RecorderNode(
            context=ctx, cli_args=['--ros-args', '-p', f'output:={tmp / "rec"}'])),
        ('replay_node', lambda: replay_node.ReplayNode(
            context=ctx, cli_args=['--ros-args', '-p', f'bag:={bag}'])),
    ]
    for label, make in made:
        node = make()
        try:
            tables[label] = declared_table(node, label)
        finally:
            if label == 'recorder_node':
                node.writer.close()
            node.destroy_node()
    for label, cls in (('sim_lifecycle_node', sim_node.SimNode),
                       ('driver_lifecycle_node', driver_node.DriverNode)):
        node = cls(context=ctx, autostart=False)
        try:
            assert node.on_configure(State(1, 'unconfigured')).name == 'SUCCESS'
            tables[label] = declared_table(node, label)
        finally:
            node.destroy_node()
    return tables


if __name__ == '__main__':
    import os
    import sys
    import tempfile

    import rclpy
    from rclpy.context import Context

    sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]  # (source)
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get('ROS_DOMAIN_ID', '177')))
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tables = node_tables(ctx, Path(tmp))
    finally:
        rclpy.try_shutdown(context=ctx)
    DATA.write_text(json.dumps(tables, indent=1, sort_keys=True) + '\n')
    print(f'{DATA}: {sum(len(t) for t in tables.values())} parameters of {len(tables)} nodes')
