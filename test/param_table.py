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
import sys
from pathlib import Path
from typing import Any

DATA = Path(__file__).parent / 'nodes' / 'data' / 'declared_parameters.json'
GRAPH = DATA.with_name('node_graphs.json')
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


def graph_table(node: Any) -> dict[str, list[list[Any]]]:
    """Return the node's own graph: its publishers, subscriptions, services and clients.

    Read through the ROS graph (what ``ros2 node info`` shows), not from rclpy's lists,
    so that what rcl creates by itself (a lifecycle node's ``~/transition_event``) is seen.
    The start mark (``ros/runtime.MARK_PREFIX``: a hidden topic named by the run's start
    time and process id, for the namesake watch) is left out: it is no part of the node's
    interface, and was never in the record.
    """
    import time

    from ipmc_motor_ros.ros.runtime import MARK_PREFIX

    name, ns = node.get_name(), node.get_namespace()

    def read() -> dict[str, Any]:
        return {
            'publishers': [row for row in node.get_publisher_names_and_types_by_node(name, ns)
                           if not row[0].startswith(MARK_PREFIX)],
            'subscriptions': node.get_subscriber_names_and_types_by_node(name, ns),
            'services': node.get_service_names_and_types_by_node(name, ns),
            'clients': node.get_client_names_and_types_by_node(name, ns),
        }
    # rclpy's own lists: wait until the graph shows every one of them (under load each kind
    # of entity is discovered in its own time)
    own = {'publishers': {p.topic_name for p in node.publishers
                          if not p.topic_name.startswith(MARK_PREFIX)},
           'subscriptions': {s.topic_name for s in node.subscriptions},
           'services': {node.resolve_service_name(s.srv_name) for s in node.services},
           'clients': {node.resolve_service_name(c.srv_name) for c in node.clients}}
    deadline = time.monotonic() + 30.0     # (a loaded host took over 10 s once)
    rows = read()
    while time.monotonic() < deadline and not all(
            own[kind] <= {n for n, _ in rows[kind]} for kind in own):
        time.sleep(0.05)
        rows = read()
    return {kind: sorted([n, sorted(t)] for n, t in found) for kind, found in rows.items()}


def tiny_bag(tmp: Path) -> Path:
    """Write a one-message bag for replay_node to open; return its path."""
    from ros_fixtures import JS, cdr, joint_state

    from ipmc_motor_ros.bag.writer import BagWriter

    bag = tmp / 'tiny'
    with BagWriter(bag) as w:
        topic = w.add_topic('/joint_states', JS)
        w.write(topic, cdr(joint_state(1, ['rotor_joint'], [0.0], [0.0], [0.0]), JS), 1, 1)
    return bag


def factories(ctx: Any, tmp: Path) -> list[tuple[str, Any, bool]]:
    """``(label, make, managed)`` for every executable's node, as its ``main`` builds it."""
    from ipmc_motor_ros.nodes import driver_node, recorder_node, replay_node, sim_node

    bag = tiny_bag(tmp)
    return [
        ('sim_node', lambda: sim_node.SimNode(context=ctx), False),
        ('driver_node', lambda: driver_node.DriverNode(context=ctx), False),
        ('recorder_node', lambda: recorder_node.RecorderNode(
            context=ctx, cli_args=['--ros-args', '-p', f'output:={tmp / "rec"}']), False),
        ('replay_node', lambda: replay_node.ReplayNode(
            context=ctx, cli_args=['--ros-args', '-p', f'bag:={bag}']), False),
        ('sim_lifecycle_node', lambda: sim_node.SimNode(context=ctx, autostart=False), True),
        ('driver_lifecycle_node',
         lambda: driver_node.DriverNode(context=ctx, autostart=False), True),
    ]


def node_tables(ctx: Any, tmp: Path, made: list[tuple[str, Any, bool]] | None = None,
                ) -> tuple[dict[str, Any], dict[str, Any]]:
    """Build every node with its shipped defaults (the lifecycle variants configured).

    Return ``({label: parameter table}, {label: graph table})``.
    """
    from rclpy.lifecycle import State

    params, graphs = {}, {}
    for label, make, managed in made if made is not None else factories(ctx, tmp):
        node = make()
        try:
            if managed:
                assert node.on_configure(State(1, 'unconfigured')).name == 'SUCCESS'
            params[label] = declared_table(node, label)
            graphs[label] = graph_table(node)
        finally:
            writer = getattr(node, 'writer', None)
            if writer is not None:
                writer.close()
            node.destroy_node()
    return params, graphs


def write_records(made_by: Any = None) -> None:
    """Build the nodes in a context of their own and rewrite both records."""
    import os
    import tempfile

    import rclpy
    from rclpy.context import Context

    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ.get('ROS_DOMAIN_ID', '177')))
    try:
        with tempfile.TemporaryDirectory() as tmp:
            made = None if made_by is None else made_by(ctx, Path(tmp))
            params, graphs = node_tables(ctx, Path(tmp), made)
    finally:
        rclpy.try_shutdown(context=ctx)
    DATA.write_text(json.dumps(params, indent=1, sort_keys=True) + '\n')
    GRAPH.write_text(json.dumps(graphs, indent=1, sort_keys=True) + '\n')
    print(f'{DATA}: {sum(len(t) for t in params.values())} parameters of {len(params)} nodes')
    print(f'{GRAPH}: the graphs of {len(graphs)} nodes')


if __name__ == '__main__':
    sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]  # (source)
    write_records()
