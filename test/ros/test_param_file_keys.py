"""Which parameter-file sections apply to a node: ours (params.section_matches) against rcl's.

rclpy reads a ``--params-file`` with rcl's parser; the overrides it hands the node are the
reference for the keys the launch helper and ``load_defaults`` accept.
"""

import pytest

from ipmc_motor_ros.settings.files import section_matches

pytestmark = pytest.mark.ros

rclpy = pytest.importorskip('rclpy')

KEYS = ('sim_node', '/sim_node', '/**/sim_node', '/**', '/*/sim_node', '/motor1/sim_node',
        'motor1/sim_node', '/motor1/*', '/motor2/sim_node', '/**/other', '/a/b/sim_node',
        '/**/b/sim_node', '/*')


@pytest.mark.parametrize('namespace', ['', '/motor1', '/a/b'])
@pytest.mark.parametrize('key', KEYS)
def test_a_section_applies_exactly_where_rcl_applies_it(tmp_path, rclpy_context, key,
                                                        namespace):
    f = tmp_path / 'p.yaml'
    f.write_text(f'"{key}":\n  ros__parameters:\n    marker: 1\n')
    from rclpy.node import Node
    node = Node('sim_node', namespace=namespace or None, context=rclpy_context,
                cli_args=['--ros-args', '--params-file', str(f)],
                automatically_declare_parameters_from_overrides=False)
    try:
        rcl_applies = 'marker' in node._parameter_overrides
        fqn = node.get_fully_qualified_name()
    finally:
        node.destroy_node()
    assert section_matches(key, fqn) == rcl_applies, (key, fqn)
