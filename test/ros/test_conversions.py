"""Model state <-> message conversions and parameter specs (no DDS)."""

import math

import numpy as np
import pytest
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker

from ipmc_motor_ros.model.motor import MotorState
from ipmc_motor_ros.ros import conversions as conv


def make_state(**over):
    n = 4
    fields = dict(
        time_s=1.25, rotor_angle_rad=7.0, rotor_speed_radps=-0.5, rotor_torque_nm=2e-5,
        load_torque_nm=0.0, input_voltage_v=np.array([1.0, -1.0, -1.0, 1.0]),
        current_a=np.array([5e-3, -5e-3, -5e-3, 5e-3]),
        polymer_voltage_v=np.array([0.8, -0.8, -0.8, 0.8]),
        curvature_1pm=np.array([4.6, -4.5, -4.5, 4.6]),
        tip_deflection_m=np.array([3e-3, -3e-3, 3e-3, -3e-3]),
        tip_velocity_mps=np.array([1e-3, 2e-3, 3e-3, 4e-3]),
        contact_force_n=np.array([0.0, 1e-3, 0.0, 0.0]))
    fields.update(over)
    assert len(fields['current_a']) == n
    return MotorState(**fields)


def test_time_msg_round_trip_and_negative():
    t = conv.time_msg(12.3456789012)
    assert (t.sec, t.nanosec) == (12, 345678901)
    assert conv.time_to_s(t) == pytest.approx(12.345678901, abs=1e-9)
    assert conv.clock_msg(2.5).clock.sec == 2
    with pytest.raises(ValueError, match='negative'):
        conv.time_msg(-1.0)


def test_rotor_joint_state_fields():
    stamp = conv.time_msg(1.25)
    js = conv.rotor_joint_state(make_state(), stamp)
    assert list(js.name) == ['rotor_joint']
    assert list(js.position) == [7.0]      # unwrapped, not folded into (-pi, pi]
    assert list(js.velocity) == [-0.5]
    assert list(js.effort) == [2e-5]
    assert js.header.stamp == stamp


def test_rotor_joint_state_never_nan():
    with pytest.raises(ValueError, match='rotor_speed_radps'):
        conv.rotor_joint_state(make_state(rotor_speed_radps=math.nan), conv.time_msg(0))


def test_a_subnormal_is_published_as_zero():
    # the tail of a decay at standstill: 2.3e-315 rad/s read as a speed by any consumer
    st = make_state(rotor_speed_radps=2.3e-315, tip_velocity_mps=np.array(
        [5e-320, 1e-3, -4e-310, 0.0]), rotor_torque_nm=-1e-310)
    js = conv.rotor_joint_state(st, conv.time_msg(0))
    assert list(js.velocity) == [0.0] and list(js.effort) == [0.0]
    act = conv.actuator_joint_state(st, ['a', 'b', 'c', 'd'], conv.time_msg(0))
    assert list(act.velocity) == [0.0, 1e-3, 0.0, 0.0]
    assert conv.rotor_joint_state(make_state(rotor_speed_radps=2.3e-308),
                                  conv.time_msg(0)).velocity[0] == 2.3e-308   # normal


def test_a_refusal_reason_is_bounded():
    # a 2000-dimension layout: the reason names it, it does not list it
    from std_msgs.msg import MultiArrayLayout
    msg = Float64MultiArray(data=[0.0] * 4, layout=MultiArrayLayout(dim=[
        MultiArrayDimension(label='x' * 50, size=1, stride=1) for _ in range(2000)]))
    chk = conv.voltages_from_msg(msg, 4, 3.0)
    assert not chk.ok and 'got 2000' in chk.reason and len(chk.reason) <= conv.MAX_REASON_CHARS


def test_actuator_joint_state_maps_tip_fields():
    names = ['a', 'b', 'c', 'd']
    st = make_state()
    js = conv.actuator_joint_state(st, names, conv.time_msg(0))
    assert list(js.name) == names
    assert np.allclose(js.position, st.tip_deflection_m)
    assert np.allclose(js.velocity, st.tip_velocity_mps)
    assert np.allclose(js.effort, st.contact_force_n)
    with pytest.raises(ValueError, match='expected 3'):
        conv.actuator_joint_state(st, names[:3], conv.time_msg(0))


def test_actuator_arrays_layout_and_values():
    st = make_state()
    arrays = conv.state_arrays(st, 4)
    assert set(arrays) == {'actuator_currents', 'actuator_curvatures', 'actuator_voltages'}
    for topic, src in (('actuator_currents', st.current_a),
                       ('actuator_curvatures', st.curvature_1pm),
                       ('actuator_voltages', st.input_voltage_v)):
        msg = arrays[topic]
        assert len(msg.layout.dim) == 1
        assert msg.layout.dim[0].label == 'actuator'
        assert msg.layout.dim[0].size == 4
        assert np.array_equal(np.asarray(msg.data), src)


def test_encoder_joint_state():
    js = conv.encoder_joint_state(1.5, 0.25, conv.time_msg(3))
    assert list(js.position) == [1.5] and list(js.velocity) == [0.25]
    assert len(js.effort) == 0


def _cmd(values, dims=None):
    msg = Float64MultiArray(data=[float(v) for v in values])
    if dims is not None:
        msg.layout.dim = [MultiArrayDimension(label='actuator', size=d, stride=d)
                          for d in dims]
    return msg


def test_voltages_accepts_good_command():
    chk = conv.voltages_from_msg(_cmd([1.0, -1.0, 0.5, 0.0], dims=[4]), 4, 10.0)
    assert chk.ok and np.array_equal(chk.value, [1.0, -1.0, 0.5, 0.0])


@pytest.mark.parametrize('values,dims,kind,text', [
    ([1.0, 2.0, 3.0], None, 'length', '3 values, expected 4'),
    ([0.0] * 5, None, 'length', '5 values'),
    ([0.0] * 4, [2, 2], 'layout', 'one dimension'),
    ([0.0] * 4, [3], 'layout', 'size 4'),
    ([0.0, math.nan, 0.0, 0.0], None, 'nonfinite', 'index [1]'),
    ([0.0, 0.0, math.inf, -math.inf], None, 'nonfinite', 'index [2, 3]'),
    ([0.0, 0.0, 0.0, 10.5], None, 'range', '10.5 V > 10 V'),
])
def test_voltages_rejections_name_the_problem(values, dims, kind, text):
    chk = conv.voltages_from_msg(_cmd(values, dims), 4, 10.0)
    assert not chk.ok
    assert chk.kind == kind
    assert text in chk.reason


def test_scalar_and_clamp():
    assert conv.scalar_from_msg(Float64(data=1.5), 'v', -2, 2).value == 1.5
    nan = conv.scalar_from_msg(Float64(data=math.nan), 'v', -2, 2)
    assert nan.kind == 'nonfinite' and 'v is nan' in nan.reason
    out = conv.scalar_from_msg(Float64(data=3.0), 'v', -2, 2)
    assert out.kind == 'range' and 'out of range' in out.reason
    clipped, sat = conv.clamp_voltages(np.array([3.0, -3.0, 1.0, 0.0]), 2.5)
    assert sat and np.array_equal(clipped, [2.5, -2.5, 1.0, 0.0])
    same, sat = conv.clamp_voltages(np.array([1.0, 0.0, 0.0, 0.0]), 2.5)
    assert not sat and np.array_equal(same, [1.0, 0.0, 0.0, 0.0])


def test_encoder_from_msg():
    js = conv.encoder_joint_state(0.5, 0.1, conv.time_msg(0))
    assert conv.encoder_from_msg(js).value == (0.5, 0.1)
    js.name = ['other']
    assert conv.encoder_from_msg(js).kind == 'name'


def test_diagnostic_status():
    st = conv.diagnostic_status('n', conv.DIAG_WARN, 'm', 'hw',
                                {'a': 1.23456789, 'b': True, 'c': 'x', 'd': 3})
    assert conv.level_of(st) == 1
    assert {kv.key: kv.value for kv in st.values} == {'a': '1.23457', 'b': 'true',
                                                       'c': 'x', 'd': '3'}


def unit_cube():
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
             (1, 5, 7, 3)]
    tris = [(q[0], q[1], q[2]) for q in quads] + [(q[0], q[2], q[3]) for q in quads]
    return v[np.array(tris)]


def test_top_face_triangles_of_a_cube():
    top = conv.top_face_triangles(unit_cube())
    assert top.shape == (2, 3, 3)
    assert np.all(top[:, :, 2] == 1.0)


def test_motor_markers():
    rotor = conv.points_from_triangles(unit_cube())
    assert len(rotor) == 36
    strips = [conv.points_from_triangles(unit_cube()[:2]) for _ in range(4)]
    arr = conv.motor_markers(rotor, math.pi / 2, strips, [0.0, 1e-3, 0.0, 0.0],
                             conv.time_msg(1), 'motor')
    assert len(arr.markers) == 5
    rot = arr.markers[0]
    assert rot.type == Marker.TRIANGLE_LIST and rot.header.frame_id == 'motor'
    assert rot.pose.orientation.z == pytest.approx(math.sin(math.pi / 4))
    assert rot.pose.orientation.w == pytest.approx(math.cos(math.pi / 4))
    assert [m.id for m in arr.markers[1:]] == [0, 1, 2, 3]
    assert arr.markers[2].color.r > 0.8 and arr.markers[2].color.g < 0.2   # in contact
    assert arr.markers[1].color.g > 0.5                                     # not in contact
    with pytest.raises(ValueError, match='shape'):
        conv.points_from_triangles(np.zeros((3, 3)))
