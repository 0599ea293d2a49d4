"""sim_node's markers from a real simulator (no DDS).

Both levels of detail, the rotor meshed once per model, the strips where the model has them.
"""

import math

import numpy as np
import pytest
from visualization_msgs.msg import Marker

from ipmc_motor_ros.model.motor import MotorSimulator, load_motor_config
from ipmc_motor_ros.ros import conversions as conv
from ipmc_motor_ros.ros.markers import STRIP_LINE_WIDTH_M, MotorMarkers


@pytest.fixture(scope='module')
def sim():
    return MotorSimulator(load_motor_config('paper_stepping'))


def test_midline_markers_follow_the_model(sim):
    sim.reset()
    sim.run(np.full((500, sim.n_actuators), 1.0))          # bend the strips, turn a bit
    markers = MotorMarkers(full_mesh=False, frame_id='motor')
    arr = markers.message(sim, conv.time_msg(2))
    rotor, strips = arr.markers[0], [m for m in arr.markers if m.ns == 'strips']
    assert rotor.type == Marker.TRIANGLE_LIST and rotor.header.frame_id == 'motor'
    assert 2 * math.atan2(rotor.pose.orientation.z, rotor.pose.orientation.w) == \
        pytest.approx(sim.state.rotor_angle_rad, abs=1e-9)
    assert len(strips) == sim.n_actuators
    for m, line in zip(strips, sim.strip_centerlines(), strict=True):
        assert m.type == Marker.LINE_STRIP and m.scale.x == STRIP_LINE_WIDTH_M
        pts = np.array([[p.x, p.y, p.z] for p in m.points])
        np.testing.assert_allclose(pts[:, :line.shape[1]], line, atol=1e-12)


class Counting:
    """A simulator that counts how often its rotor mesh is asked for."""

    def __init__(self, sim):
        self.sim, self.rotor_calls = sim, 0

    def rotor_triangles(self):
        self.rotor_calls += 1
        return self.sim.rotor_triangles()

    def __getattr__(self, name):
        return getattr(self.sim, name)


def test_the_rotor_is_meshed_once_per_model(sim):
    markers = MotorMarkers(full_mesh=False, frame_id='motor')
    a, b = Counting(sim), Counting(MotorSimulator(load_motor_config('paper_literal')))
    for _ in range(3):
        markers.message(a, conv.time_msg(1))
    assert a.rotor_calls == 1
    literal = markers.message(b, conv.time_msg(1))       # a reloaded model: its own rotor
    assert b.rotor_calls == 1
    def reach(arr):
        return max(math.hypot(p.x, p.y) for p in arr.markers[0].points)

    assert reach(literal) == pytest.approx(b.config.rotor.tooth_tip_radius_m, rel=0.05)
    assert reach(markers.message(a, conv.time_msg(1))) == pytest.approx(
        a.config.rotor.tooth_tip_radius_m, rel=0.05)


def test_full_mesh_markers_are_surface_triangles(sim):
    arr = MotorMarkers(full_mesh=True, frame_id='motor').message(sim, conv.time_msg(1))
    strips = [m for m in arr.markers if m.ns == 'strips']
    assert all(m.type == Marker.TRIANGLE_LIST for m in strips)
    assert len(strips[0].points) == 3 * len(sim.strip_triangles()[0])
    top_only = MotorMarkers(full_mesh=False, frame_id='motor').message(sim, conv.time_msg(1))
    assert len(arr.markers[0].points) > len(top_only.markers[0].points)


def test_contact_arrows_show_the_force_on_the_rotor_and_go_when_it_ends(sim):
    from ipmc_motor_ros.model.render import ARROW_LIFT_M, ARROW_M_PER_N, ARROW_MAX_M
    sim.reset()
    markers = MotorMarkers(full_mesh=False, frame_id='motor')
    for _ in range(40):                      # the paper's drive until a strip pushes
        sim.run(np.tile([2.0, 2.0, -2.0, -2.0], (50, 1)))
        if sim.contacts():
            break
    contacts = sim.contacts()
    assert contacts
    arr = markers.message(sim, conv.time_msg(1))
    arrows = [m for m in arr.markers if m.ns == 'contacts' and m.action == Marker.ADD]
    assert len(arrows) == len(contacts)
    top = 0.5 * sim.config.rotor.thickness_m + ARROW_LIFT_M
    for m, c in zip(arrows, contacts, strict=True):
        tail, tip = (np.array([p.x, p.y, p.z]) for p in m.points)
        # ends at the contact point, above the rotor's top face, along the force on the
        # rotor, its length the force's, capped
        np.testing.assert_allclose(tip, [*c.point_m, top], atol=1e-15)
        assert tail[2] == tip[2]
        f = -np.asarray(c.force_n)
        length = min(ARROW_M_PER_N * np.hypot(*f), ARROW_MAX_M)
        np.testing.assert_allclose(tip[:2] - tail[:2], length * f / np.hypot(*f), atol=1e-15)
        assert m.scale.z == pytest.approx(0.3 * length, rel=1e-12)   # the head's length
    sim.reset()                               # no contact: the arrows are deleted
    gone = markers.message(sim, conv.time_msg(2))
    assert sorted(m.id for m in gone.markers if m.action == Marker.DELETE) == \
        list(range(len(contacts)))
