"""Every conversion between the ROS-free model state and ROS messages, in one module.

The nodes stay thin: they call the model, then these functions. Nothing here talks to
the ROS graph (no node, no publisher), so all of it is tested without DDS.

Units are REP 103: rad, rad/s, N m, m, m/s, N, V, A, 1/m, s.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64, Float64MultiArray, Header, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray

from ..model.errors import excerpt
from ..model.render import (
    ARROW_COLOR,
    ARROW_HEAD_FRACTION,
    ARROW_SHAFT_M,
    CONTACT_COLOR,
    ROTOR_COLOR,
    STRIP_COLOR,
)
from ..model.state_fields import (
    ACTUATOR_DIM_LABEL,
    ACTUATOR_FIELDS,
    ARRAY_TOPICS,
    ROTOR_FIELDS,
    ROTOR_JOINT,
)

# diagnostic_msgs/DiagnosticStatus levels as plain ints (the message stores them as bytes).
DIAG_OK = 0
DIAG_WARN = 1
DIAG_ERROR = 2
DIAG_STALE = 3


# --------------------------------------------------------------------------- time
def time_msg(t_s: float) -> Time:
    """Return ``t_s`` (seconds, >= 0) as builtin_interfaces/Time, rounded to the nanosecond."""
    ns = int(round(float(t_s) * 1e9))
    if ns < 0:
        raise ValueError(f'time {t_s!r} s is negative; a ROS stamp cannot be')
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_to_s(stamp: Time) -> float:
    """Return a builtin_interfaces/Time as float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def clock_msg(t_s: float) -> Clock:
    """Return a rosgraph_msgs/Clock carrying the simulated time ``t_s``."""
    return Clock(clock=time_msg(t_s))


def header(stamp: Time, frame_id: str = '') -> Header:
    """Return a std_msgs/Header."""
    return Header(stamp=stamp, frame_id=frame_id)


# --------------------------------------------------------------------------- state -> msgs
#: The smallest normal double: a published value below it in magnitude (a subnormal, the
#: tail of a decay at standstill, as 2.3e-315 rad/s) is published as 0.
_TINY = sys.float_info.min


def _finite(x: float, name: str) -> float:
    v = float(x)
    if not math.isfinite(v):
        raise ValueError(f'{name} is {v!r}; the model produced a non-finite value')
    return v if abs(v) >= _TINY else 0.0


def _finite_array(a: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f'{name} has {arr.size} values, expected {n}')
    if not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} holds a non-finite value: {excerpt(arr.tolist())}')
    tiny = np.abs(arr) < _TINY
    if tiny.any():
        arr = np.where(tiny, 0.0, arr)
    return arr


def rotor_joint_state(state: Any, stamp: Time, joint_name: str = ROTOR_JOINT) -> JointState:
    """Return the rotor as sensor_msgs/JointState: angle (unwrapped), speed, net torque.

    Raises ValueError when a field is not finite: a JointState is never published with NaN.
    """
    return JointState(header=header(stamp), name=[joint_name], **{
        field: [_finite(getattr(state, attr), attr)] for field, attr in ROTOR_FIELDS.items()})


def actuator_joint_state(state: Any, names: Sequence[str], stamp: Time) -> JointState:
    """Return the actuator tips as sensor_msgs/JointState.

    position = tip deflection (m), velocity = tip velocity (m/s), effort = tip contact
    force (N), one entry per name in ``names`` (the model's actuator order).
    """
    n = len(names)
    return JointState(header=header(stamp), name=list(names), **{
        field: _finite_array(getattr(state, attr), n, attr)
        for field, attr in ACTUATOR_FIELDS.items()})


def encoder_joint_state(position_rad: float, velocity_radps: float, stamp: Time,
                        joint_name: str = ROTOR_JOINT) -> JointState:
    """Return an encoder reading of the rotor joint (no effort field: an encoder has none)."""
    return JointState(
        header=header(stamp),
        name=[joint_name],
        position=[_finite(position_rad, 'encoder position')],
        velocity=[_finite(velocity_radps, 'encoder velocity')],
    )


def actuator_array(values: Any, n: int, label: str = ACTUATOR_DIM_LABEL,
                   name: str = 'values') -> Float64MultiArray:
    """Return N per-actuator values as Float64MultiArray with ``layout.dim[0]`` = (label, N).

    This is the ros2_control forward-command layout: one dimension, stride N.
    """
    arr = _finite_array(values, n, name)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=label, size=n, stride=n)]
    msg.layout.data_offset = 0
    msg.data = arr
    return msg


def state_arrays(state: Any, n: int) -> dict[str, Float64MultiArray]:
    """Return the three per-actuator arrays the sim publishes, keyed by topic name."""
    return {topic: actuator_array(getattr(state, attr), n, name=attr)
            for topic, attr in ARRAY_TOPICS.items()}


# --------------------------------------------------------------------------- msgs -> inputs
#: The longest reason a refusal keeps (a 2000-dimension layout is named, not listed).
MAX_REASON_CHARS = 200


@dataclass(frozen=True)
class Checked:
    """Result of validating an incoming command: ``value`` when ok, else ``reason``."""

    value: Any = None
    reason: str = ''
    kind: str = ''   # class of the rejection: 'length', 'layout', 'nonfinite', 'range', ...

    def __post_init__(self) -> None:
        # a reason goes into every diagnostics message until the next one: bounded
        if len(self.reason) > MAX_REASON_CHARS:
            object.__setattr__(self, 'reason', self.reason[:MAX_REASON_CHARS - 3] + '...')

    @property
    def ok(self) -> bool:
        """Return True when the command was accepted."""
        return not self.reason


def voltages_from_msg(msg: Float64MultiArray, n: int, reject_above_v: float) -> Checked:
    """Validate a phase-voltage command: N finite values, each |U| <= ``reject_above_v``.

    A layout, when given, must be one dimension of size N. Returns ``Checked(value=(N,)
    float array)`` or ``Checked(reason=...)`` naming the problem; never raises on bad data.
    """
    data = np.asarray(msg.data, dtype=float)
    if data.shape != (n,):
        return Checked(reason=f'phase_voltages has {data.size} values, expected {n} '
                       f'(one per actuator)', kind='length')
    dims = list(msg.layout.dim)
    if dims and (len(dims) != 1 or int(dims[0].size) != n):
        return Checked(reason='phase_voltages layout must be one dimension of size '
                       f'{n}, got {len(dims)}: '
                       f'{excerpt([(d.label[:20], int(d.size)) for d in dims[:4]])}',
                       kind='layout')
    if not np.all(np.isfinite(data)):
        bad = [i for i, v in enumerate(data) if not math.isfinite(v)]
        return Checked(reason=f'phase_voltages holds non-finite values at index {bad}: '
                       f'{excerpt(data.tolist())}', kind='nonfinite')
    peak = float(np.max(np.abs(data)))
    if peak > reject_above_v:
        return Checked(reason=f'phase_voltages out of range: |U| = {peak:.6g} V > '
                       f'{reject_above_v:.6g} V (reject_voltage)', kind='range')
    return Checked(value=data.copy())


def scalar_from_msg(msg: Float64, name: str, low: float, high: float) -> Checked:
    """Validate a std_msgs/Float64 command: finite and inside [low, high]."""
    v = float(msg.data)
    if not math.isfinite(v):
        return Checked(reason=f'{name} is {v!r}; a finite value is required',
                       kind='nonfinite')
    if not low <= v <= high:
        return Checked(reason=f'{name} = {v:.6g} out of range [{low:.6g}, {high:.6g}]',
                       kind='range')
    return Checked(value=v)


def encoder_from_msg(msg: JointState, joint_name: str = ROTOR_JOINT) -> Checked:
    """Return ``(position_rad, velocity_radps)`` of ``joint_name`` from an encoder reading."""
    try:
        i = list(msg.name).index(joint_name)
    except ValueError:
        return Checked(reason=f'encoder message has no joint {joint_name!r} '
                       f'(names: {list(msg.name)})', kind='name')
    if len(msg.position) <= i:
        return Checked(reason=f'encoder message has no position for {joint_name!r}',
                       kind='length')
    pos = float(msg.position[i])
    vel = float(msg.velocity[i]) if len(msg.velocity) > i else 0.0
    if not (math.isfinite(pos) and math.isfinite(vel)):
        return Checked(reason=f'encoder reading is not finite: position {pos}, velocity {vel}',
                       kind='nonfinite')
    return Checked(value=(pos, vel))


def joint_command_from_msg(msg: JointState, command: str,
                           joint_name: str = ROTOR_JOINT) -> Checked:
    """Return the ``command`` (position rad or velocity rad/s) of ``joint_name``.

    The topic_based_ros2_control convention: a JointState naming the joints with the
    commanded interface's array filled (position or velocity).
    """
    try:
        i = list(msg.name).index(joint_name)
    except ValueError:
        return Checked(reason=f'joint command has no joint {joint_name!r} '
                       f'(names: {list(msg.name)})', kind='name')
    values = msg.position if command == 'position' else msg.velocity
    if len(values) <= i:
        return Checked(reason=f'joint command has no {command} for {joint_name!r} (the '
                       f'drive takes {command} commands: its command parameter)',
                       kind='interface')
    v = float(values[i])
    if not math.isfinite(v):
        return Checked(reason=f'joint command {command} is {v!r}; a finite value is '
                       'required', kind='nonfinite')
    return Checked(value=v)


def trajectory_from_msg(msg: Any, joint_name: str = ROTOR_JOINT) -> Checked:
    """Return ``(times_s, positions_rad, velocities_radps or None)`` from a trajectory.

    Of ``joint_name`` in a trajectory_msgs/JointTrajectory: its points' time_from_start,
    positions and (all or none) velocities.
    """
    try:
        i = list(msg.joint_names).index(joint_name)
    except ValueError:
        return Checked(reason=f'trajectory has no joint {joint_name!r} '
                       f'(joint_names: {list(msg.joint_names)})', kind='name')
    times, pos, vel = [], [], []
    for k, pt in enumerate(msg.points):
        if len(pt.positions) <= i:
            return Checked(reason=f'trajectory point {k} has no position for '
                           f'{joint_name!r}', kind='length')
        times.append(pt.time_from_start.sec + 1e-9 * pt.time_from_start.nanosec)
        pos.append(float(pt.positions[i]))
        vel.append(float(pt.velocities[i]) if len(pt.velocities) > i else None)
    if any(v is None for v in vel) and not all(v is None for v in vel):
        return Checked(reason='trajectory: velocities on some points and not others',
                       kind='length')
    return Checked(value=(times, pos, None if not vel or vel[0] is None else vel))


def clamp_voltages(values: np.ndarray, limit_v: float) -> tuple[np.ndarray, bool]:
    """Clamp to [-limit_v, limit_v]; return the clamped array and whether any value was cut."""
    clipped = np.clip(values, -limit_v, limit_v)
    return clipped, bool(np.any(clipped != values))


# --------------------------------------------------------------------------- diagnostics
def diagnostic_status(name: str, level: int, message: str, hardware_id: str,
                      values: Mapping[str, Any]) -> DiagnosticStatus:
    """Return a DiagnosticStatus; floats are printed with 6 significant digits."""
    def fmt(v: Any) -> str:
        if isinstance(v, bool):
            return 'true' if v else 'false'
        if isinstance(v, float):
            return f'{v:.6g}'
        return str(v)
    return DiagnosticStatus(
        level=bytes([int(level)]), name=name, message=message, hardware_id=hardware_id,
        values=[KeyValue(key=str(k), value=fmt(v)) for k, v in values.items()])


def diagnostic_array(node_name: str, what: str, hardware: str, level: int, message: str,
                     values: Mapping[str, Any], stamp: Any) -> Any:
    """Return the /diagnostics message of node ``node_name``: one status of ``what``."""
    from diagnostic_msgs.msg import DiagnosticArray
    arr = DiagnosticArray(status=[diagnostic_status(
        f'{node_name}: {what}', level, message, f'{hardware}:{node_name}', values)])
    arr.header.stamp = stamp
    return arr


def level_of(status: DiagnosticStatus) -> int:
    """Return a DiagnosticStatus level as an int."""
    lv = status.level
    return lv[0] if isinstance(lv, (bytes, bytearray)) else int(lv)


# --------------------------------------------------------------------------- markers


def yaw_quaternion(yaw_rad: float) -> Quaternion:
    """Return the quaternion of a rotation by ``yaw_rad`` about +z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw_rad), w=math.cos(0.5 * yaw_rad))


def top_face_triangles(triangles: np.ndarray, min_cos: float = 0.7) -> np.ndarray:
    """Return the triangles of the upper (+z) face of a surface mesh: what a view along -z sees.

    A triangle is kept when its normal is within acos(``min_cos``) of the z axis and its
    centroid lies in the upper half of the mesh's z extent (winding-independent).
    """
    tri = _triangles(triangles)
    if tri.shape[0] == 0:
        return tri
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norm = np.linalg.norm(n, axis=1)
    cz = tri[:, :, 2].mean(axis=1)
    mid = 0.5 * (tri[:, :, 2].min() + tri[:, :, 2].max())
    keep = (np.abs(n[:, 2]) >= min_cos * np.where(norm > 0, norm, np.inf)) & (cz >= mid)
    return tri[keep]


def _triangles(triangles: Any) -> np.ndarray:
    tri = np.asarray(triangles, dtype=float)
    if tri.ndim != 3 or tri.shape[1:] != (3, 3):
        raise ValueError(f'triangles must have shape (T, 3, 3), got {tri.shape}')
    return tri


def points_from_triangles(triangles: np.ndarray) -> list[Point]:
    """Return the vertices of (T, 3, 3) triangles as a flat Point list (TRIANGLE_LIST order).

    Cost: building and serializing a Point takes about 5 us in rclpy, so the nodes draw
    the top faces only by default (see :func:`top_face_triangles`).
    """
    tri = _triangles(triangles)
    return [Point(x=x, y=y, z=z) for x, y, z in tri.reshape(-1, 3).tolist()]


def triangle_marker(points: list[Point], ns: str, marker_id: int, stamp: Time, frame_id: str,
                    color: Iterable[float], yaw_rad: float = 0.0) -> Marker:
    """Return a TRIANGLE_LIST marker of ``points`` rotated by ``yaw_rad`` about z."""
    r, g, b, a = color
    return Marker(
        header=header(stamp, frame_id), ns=ns, id=marker_id, type=Marker.TRIANGLE_LIST,
        action=Marker.ADD, pose=Pose(orientation=yaw_quaternion(yaw_rad)),
        scale=Vector3(x=1.0, y=1.0, z=1.0), color=ColorRGBA(r=r, g=g, b=b, a=a),
        points=points, frame_locked=False)


def points_from_polyline(points: np.ndarray) -> list[Point]:
    """Return (P, 3) points as a Point list (LINE_STRIP order)."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f'polyline must have shape (P, 3), got {pts.shape}')
    return [Point(x=x, y=y, z=z) for x, y, z in pts.tolist()]


def motor_markers(rotor_points: list[Point], rotor_angle_rad: float,
                  strip_points: Sequence[list[Point]], contact_force_n: Any, stamp: Time,
                  frame_id: str, strip_line_width_m: float | None = None,
                  arrows: Any = None, arrows_before: int = 0) -> MarkerArray:
    """Return the motor as a MarkerArray: the rotor turned by its angle and each strip.

    ``rotor_points`` are in the rotor frame (built once; the rotor angle goes into the
    marker pose); ``strip_points`` are the deformed strips in the motor frame: triangles
    (TRIANGLE_LIST), or mid-lines drawn as LINE_STRIP of ``strip_line_width_m`` when it is
    given. A strip in contact (force > 0) is drawn red. ``arrows`` (rows tail x, y, z, tip
    x, y, z from :func:`..model.render.contact_arrows`): the contact forces on the rotor, as
    ARROW markers ``contacts`` 0, 1, ...; the ids from there up to ``arrows_before`` (the
    last message's count) are deleted (contacts that ended).
    """
    forces = np.asarray(contact_force_n, dtype=float).reshape(-1)
    markers = [triangle_marker(rotor_points, 'rotor', 0, stamp, frame_id, ROTOR_COLOR,
                               _finite(rotor_angle_rad, 'rotor_angle_rad'))]
    for k, pts in enumerate(strip_points):
        pushing = k < forces.size and forces[k] > 0.0
        m = triangle_marker(pts, 'strips', k, stamp, frame_id,
                            CONTACT_COLOR if pushing else STRIP_COLOR)
        if strip_line_width_m is not None:
            m.type = Marker.LINE_STRIP
            m.scale = Vector3(x=float(strip_line_width_m), y=0.0, z=0.0)
        markers.append(m)
    r, g, b, a = ARROW_COLOR
    for i, row in enumerate(np.zeros((0, 6)) if arrows is None else np.asarray(arrows)):
        tail, tip = (Point(x=float(v[0]), y=float(v[1]), z=float(v[2]))
                     for v in (row[:3], row[3:]))
        markers.append(Marker(
            header=header(stamp, frame_id), ns='contacts', id=i, type=Marker.ARROW,
            action=Marker.ADD, pose=Pose(orientation=Quaternion(w=1.0)),
            scale=Vector3(x=ARROW_SHAFT_M, y=2 * ARROW_SHAFT_M,
                          z=ARROW_HEAD_FRACTION * float(np.linalg.norm(row[3:] - row[:3]))),
            color=ColorRGBA(r=r, g=g, b=b, a=a), points=[tail, tip]))
    n = 0 if arrows is None else len(arrows)
    markers += [Marker(header=header(stamp, frame_id), ns='contacts', id=i,
                       action=Marker.DELETE) for i in range(n, arrows_before)]
    return MarkerArray(markers=markers)
