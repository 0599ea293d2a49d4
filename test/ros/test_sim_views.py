"""sim_node's views (ros/sim_views.py) on a node the test writes: no graph, a real model.

The markers at visualization_rate and never at 0, the URDF only where the node publishes
it, a marker message that cannot be made logged and the tick going on.
"""

from types import SimpleNamespace

import pytest

from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.ros import conversions as conv
from ipmc_motor_ros.ros.sim_views import ModelViews
from ipmc_motor_ros.ros.urdf import robot_description


class Publisher:
    def __init__(self, topic):
        self.topic, self.sent = topic, []

    def publish(self, msg):
        self.sent.append(msg)


class Node:
    """What ModelViews asks of a node: publishers, a logger."""

    def __init__(self):
        self.pubs, self.errors = {}, []

    def create_publisher(self, kind, topic, qos):
        self.pubs[topic] = Publisher(topic)
        return self.pubs[topic]

    def get_logger(self):
        return SimpleNamespace(error=lambda text, **kw: self.errors.append(text))


def settings(rate_hz, full_mesh=False, frame_id='', prefix='m1_'):
    return SimpleNamespace(visualization_rate_hz=rate_hz, visualization_full_mesh=full_mesh,
                           frame_id=frame_id, joint_prefix=prefix)


@pytest.fixture(scope='module')
def sim():
    return MotorSimulator(load_motor_config('paper_stepping'))


def test_markers_at_the_rate_and_never_at_zero(sim):
    node = Node()
    views = ModelViews(node, publish_description=False)
    views.apply(settings(10.0))
    assert views.frame_id == 'm1_motor'                     # <joint_prefix>motor
    for now in (0.0, 0.05, 0.099, 0.1, 0.15, 0.2):
        views.publish(now, sim, conv.time_msg(now))
    sent = node.pubs['visualization'].sent
    assert [m.markers[0].header.stamp.nanosec for m in sent] == [0, 100_000_000, 200_000_000]
    views.apply(settings(0.0))
    views.publish(10.0, sim, conv.time_msg(10.0))
    assert len(sent) == 3
    assert 'robot_description' not in node.pubs


def test_the_detail_and_the_frame_follow_the_settings(sim):
    node = Node()
    views = ModelViews(node, publish_description=False)
    views.apply(settings(1.0, frame_id='base'))
    line = views.markers
    views.apply(settings(1.0, frame_id='base'))
    assert views.markers is line                             # (its rotor mesh kept)
    views.apply(settings(1.0, full_mesh=True, frame_id='base'))
    assert views.markers is not line and views.markers.full_mesh and views.frame_id == 'base'


def test_the_description_is_the_models_urdf(sim):
    node = Node()
    views = ModelViews(node, publish_description=True)
    views.describe(sim.config, 'm1_')
    msg, = node.pubs['robot_description'].sent
    assert msg.data == robot_description(sim.config, prefix='m1_')


def test_a_marker_that_cannot_be_made_is_logged_not_raised(sim):
    node = Node()
    views = ModelViews(node, publish_description=False)
    views.apply(settings(10.0))
    broken = SimpleNamespace(rotor_triangles=lambda: 1 / 0)
    views.publish(0.0, broken, conv.time_msg(0.0))
    assert node.pubs['visualization'].sent == []
    assert len(node.errors) == 1 and node.errors[0].startswith('markers not published:')
