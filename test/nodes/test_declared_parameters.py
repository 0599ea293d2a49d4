"""Every node declares the parameters, and has the graph, it had before the settings schema.

The record (``data/declared_parameters.json``) was written by ``test/param_table.py`` from
the nodes as they were before the typed settings replaced their hand-written specs; it is
read through rclpy's own ``describe_parameters``, so it holds what a user sees with
``ros2 param describe``: the names, types, defaults, ranges, read-only flags, constraints
and descriptions. A deliberate change of a parameter rewrites it (the script) in the same
commit, where the diff shows it.

The graph record (``data/node_graphs.json``) holds each node's publishers, subscriptions,
services and clients with their types, read from the ROS graph (what ``ros2 node info``
shows). It was first written from the nodes as they were before issue 27 (by running this
writer against that commit's modules); its one change since is the ``~/transition_event``
publisher that rcl gives the plain sim_node and driver_node now that they are managed nodes
configuring and activating themselves (docs/architecture.md).
"""

import json

import pytest
from param_table import DATA, GRAPH, node_tables

pytestmark = pytest.mark.ros


def test_every_node_declares_the_recorded_parameters_and_graph(rclpy_context, tmp_path):
    recorded = json.loads(DATA.read_text())
    params, graphs = node_tables(rclpy_context, tmp_path)
    now = json.loads(json.dumps(params))                                 # (as JSON holds it)
    assert sorted(now) == sorted(recorded)
    assert json.loads(json.dumps(graphs)) == json.loads(GRAPH.read_text())
    for node, table in recorded.items():
        assert sorted(now[node]) == sorted(table), node
        for name, row in table.items():
            assert now[node][name] == row, (node, name)


#: What a node's ``--help`` lists but its graph at the shipped defaults does not have.
CONDITIONAL = {('sim_node', '/clock')}        # (only when real_time_factor != 1)


def _resolved(node, name):
    return f'/{node}/{name[2:]}' if name.startswith('~/') else '/' + name.lstrip('/')


def _full_type(words):
    package, _, name = words.split(':')[0].split(',')[0].split()[0].partition('/')
    return f'{package}/msg/{name}'


@pytest.mark.parametrize('node, topics, services', [
    ('sim_node', 'SIM_TOPICS', 'SIM_SERVICES'),
    ('driver_node', 'DRIVER_TOPICS', 'DRIVER_SERVICES')])
def test_the_help_lists_what_the_graph_has(node, topics, services):
    # every topic and service of --help (ros/interfaces.py) is in the recorded graph,
    # with the type it names, in the direction it names
    from ipmc_motor_ros.ros import interfaces
    graph = json.loads(GRAPH.read_text())[node]
    kinds = {'pub': 'publishers', 'sub': 'subscriptions'}
    for direction, name, words in getattr(interfaces, topics):
        if (node, _resolved(node, name)) in CONDITIONAL:
            continue
        have = dict((n, t) for n, t in graph[kinds[direction]])
        assert _resolved(node, name) in have, (direction, name)
        assert have[_resolved(node, name)] == [_full_type(words)], (name, words)
    have = dict((n, t) for n, t in graph['services'])
    for name, kind, _ in getattr(interfaces, services):
        package, _, short = kind.partition('/')
        assert have[_resolved(node, name)] == [f'{package}/srv/{short}'], name
