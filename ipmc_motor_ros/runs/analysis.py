"""Time series and the run summary of a recorded motor run (the topics of the sim node).

The sim publishes, per tick and with one header stamp: ``joint_states`` (rotor_joint angle,
speed, torque), ``actuator_states`` (tip deflection, velocity, contact force per actuator) and
``actuator_currents`` / ``actuator_curvatures`` / ``actuator_voltages`` (Float64MultiArray, no
header). Times are simulated time from the header stamps; a Float64MultiArray message gets the
stamp of the stamped message published closest to it (same tick, same publisher), so runs at any
real-time factor plot against simulated time. Without stamps, log (receive) time is used.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..bag.errors import BagReadError
from ..bag.reader import BagReader

ROTOR_JOINT = 'rotor_joint'
STEP_ANGLE = math.pi / 2  # one step of the stepping drive: a quarter turn (90 deg)

JOINT_STATE = 'sensor_msgs/msg/JointState'
MULTI_ARRAY = 'std_msgs/msg/Float64MultiArray'


@dataclass
class Series:
    """One topic's samples: times (s from the run start) and values (samples x channels)."""

    t: np.ndarray
    values: np.ndarray
    labels: list[str] = field(default_factory=list)


@dataclass
class RunData:
    """The time series of a run, each ``None`` when its topic is not in the bag."""

    rotor_angle: Series | None = None  # rad, unwrapped (1 channel)
    rotor_speed: Series | None = None  # rad/s
    voltages: Series | None = None  # V per actuator
    currents: Series | None = None  # A per actuator
    curvatures: Series | None = None  # 1/m per actuator
    contact_forces: Series | None = None  # N per actuator (actuator_states effort)
    deflections: Series | None = None  # m per actuator (actuator_states position)
    actuator_names: list[str] = field(default_factory=list)
    time_source: str = 'header stamps'


@dataclass
class RunSummary:
    """The printed summary of a run (SI units)."""

    duration_s: float
    steps: int
    rotor_advance_rad: float
    mean_speed_rad_s: float
    mean_speed_rpm: float
    peak_current_a: dict[str, float]
    rms_current_a: dict[str, float]
    energy_j: float
    messages: int
    time_source: str

    def as_dict(self) -> dict:
        """Return the summary as a plain dictionary."""
        return asdict(self)

    def lines(self) -> list[str]:
        """Return the summary as text lines."""
        advance_deg = math.degrees(self.rotor_advance_rad)
        out = [
            f'duration:          {self.duration_s:.3f} s ({self.time_source})',
            f'steps made:        {self.steps} (rotor advance {advance_deg:.1f} deg / 90 deg, '
            'rounded)',
            f'mean speed:        {self.mean_speed_rad_s:.4f} rad/s '
            f'({self.mean_speed_rpm:.3f} rpm)',
        ]
        for name in self.peak_current_a:
            out.append(f'current {name}:   peak {self.peak_current_a[name] * 1e3:.2f} mA, '
                       f'RMS {self.rms_current_a[name] * 1e3:.2f} mA')
        out.append(f'electrical energy: {self.energy_j:.4f} J (sum of integral V*I dt)')
        return out


def find_topic(bag: BagReader, basename: str, msgtype: str) -> str | None:
    """Return the bag topic named ``basename`` in any namespace with type ``msgtype``."""
    matches = [t.name for t in bag.topics.values()
               if t.msgtype == msgtype and t.name.rstrip('/').split('/')[-1] == basename]
    if not matches:
        return None
    return min(matches, key=lambda n: (n.count('/'), n))


def _stamp_ns(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def load_run(path: Path | str) -> RunData:
    """Read the run's time series from the bag at ``path``."""
    with BagReader(path) as bag:
        topics = {
            'joint_states': find_topic(bag, 'joint_states', JOINT_STATE),
            'actuator_states': find_topic(bag, 'actuator_states', JOINT_STATE),
            'actuator_voltages': find_topic(bag, 'actuator_voltages', MULTI_ARRAY),
            'actuator_currents': find_topic(bag, 'actuator_currents', MULTI_ARRAY),
            'actuator_curvatures': find_topic(bag, 'actuator_curvatures', MULTI_ARRAY),
        }
        by_topic = {v: k for k, v in topics.items() if v}
        if not by_topic:
            raise BagReadError(f'{path}: none of the motor topics (joint_states, actuator_*) '
                               'is in this bag')
        stamped_pub: list[int] = []  # publish time -> stamp of stamped messages
        stamped_val: list[int] = []
        raw: dict[str, list] = {k: [] for k in topics}
        names: list[str] = []
        for msg, decoded in bag.decoded(list(by_topic)):
            key = by_topic[msg.topic]
            if key in ('joint_states', 'actuator_states'):
                stamp = _stamp_ns(decoded)
                stamped_pub.append(msg.publish_time or msg.log_time)
                stamped_val.append(stamp)
                if key == 'joint_states':
                    idx = list(decoded.name).index(ROTOR_JOINT) if ROTOR_JOINT in \
                        decoded.name else 0
                    pos = decoded.position[idx] if len(decoded.position) > idx else math.nan
                    vel = decoded.velocity[idx] if len(decoded.velocity) > idx else math.nan
                    raw[key].append((stamp, msg.log_time, pos, vel))
                else:
                    names = list(decoded.name) or names
                    raw[key].append((stamp, msg.log_time, list(decoded.effort),
                                     list(decoded.position)))
            else:
                raw[key].append((msg.publish_time or msg.log_time, msg.log_time,
                                 list(decoded.data)))

    use_stamps = bool(stamped_val) and any(stamped_val)
    data = RunData(time_source='header stamps' if use_stamps else 'log time')
    pub = np.asarray(stamped_pub, dtype=np.int64)
    val = np.asarray(stamped_val, dtype=np.int64)
    order = np.argsort(pub, kind='stable')
    pub, val = pub[order], val[order]

    def to_stamp(pub_times: np.ndarray) -> np.ndarray:
        """Stamp of the stamped message published nearest to each of ``pub_times``."""
        idx = np.clip(np.searchsorted(pub, pub_times), 1, len(pub) - 1) if len(pub) > 1 \
            else np.zeros(len(pub_times), dtype=int)
        if len(pub) > 1:
            left = pub_times - pub[idx - 1] <= pub[idx] - pub_times
            idx = np.where(left, idx - 1, idx)
        return val[idx]

    starts = []
    times: dict[str, np.ndarray] = {}
    for key, rows in raw.items():
        if not rows:
            continue
        if key in ('joint_states', 'actuator_states'):
            t = np.array([r[0] if use_stamps else r[1] for r in rows], dtype=np.int64)
        else:
            first = np.array([r[0] for r in rows], dtype=np.int64)
            t = to_stamp(first) if use_stamps else np.array([r[1] for r in rows], np.int64)
        times[key] = t
        starts.append(int(t.min()))
    t0 = min(starts)

    def seconds(key: str) -> np.ndarray:
        return (times[key] - t0) / 1e9

    def matrix(rows: list, col: int) -> np.ndarray:
        width = max((len(r[col]) for r in rows), default=0)
        out = np.full((len(rows), width), np.nan)
        for i, r in enumerate(rows):
            out[i, :len(r[col])] = r[col]
        return out

    width = 0
    for key in ('actuator_voltages', 'actuator_currents', 'actuator_curvatures'):
        if raw[key]:
            width = max(width, matrix(raw[key], 2).shape[1])
    if raw['actuator_states']:
        width = max(width, matrix(raw['actuator_states'], 2).shape[1])
    labels = names if len(names) == width else [f'ipmc_{i + 1}' for i in range(width)]
    data.actuator_names = labels
    if raw['joint_states']:
        rows = raw['joint_states']
        t = seconds('joint_states')
        data.rotor_angle = Series(t, np.array([[r[2]] for r in rows]), [ROTOR_JOINT])
        data.rotor_speed = Series(t, np.array([[r[3]] for r in rows]), [ROTOR_JOINT])
    if raw['actuator_states']:
        t = seconds('actuator_states')
        data.contact_forces = Series(t, matrix(raw['actuator_states'], 2), labels)
        data.deflections = Series(t, matrix(raw['actuator_states'], 3), labels)
    for key, attr in (('actuator_voltages', 'voltages'), ('actuator_currents', 'currents'),
                      ('actuator_curvatures', 'curvatures')):
        if raw[key]:
            setattr(data, attr, Series(seconds(key), matrix(raw[key], 2), labels))
    for series in (data.rotor_angle, data.rotor_speed, data.voltages, data.currents,
                   data.curvatures, data.contact_forces, data.deflections):
        if series is not None:
            order = np.argsort(series.t, kind='stable')
            series.t, series.values = series.t[order], series.values[order]
    return data


def summarize(data: RunData, messages: int = 0) -> RunSummary:
    """Return the run summary of ``data``.

    - duration: time span of joint_states (else of the currents);
    - steps: net rotor advance divided by the 90 deg step angle, rounded to an integer
      (signed: negative when the rotor turned backwards), so a drive that moved the rotor
      12 quarter turns gives 12 even with the tooth-contact overshoot of each step;
    - mean speed: net advance / duration;
    - peak (max |I|) and RMS current per actuator, over the samples;
    - electrical energy: sum over actuators of the trapezoidal integral of V*I dt on the
      current samples' times, the voltage linearly interpolated there.
    """
    span = data.rotor_angle or data.currents or data.voltages
    if span is None or len(span.t) == 0:
        raise BagReadError('no joint_states or actuator topics to summarize')
    duration = float(span.t[-1] - span.t[0]) if len(span.t) > 1 else 0.0
    advance = 0.0
    if data.rotor_angle is not None and len(data.rotor_angle.t):
        angle = data.rotor_angle.values[:, 0]
        finite = angle[np.isfinite(angle)]
        advance = float(finite[-1] - finite[0]) if len(finite) else 0.0
    speed = advance / duration if duration > 0 else 0.0
    peak: dict[str, float] = {}
    rms: dict[str, float] = {}
    energy = 0.0
    if data.currents is not None and len(data.currents.t):
        cur = data.currents
        for k, name in enumerate(cur.labels):
            i_k = cur.values[:, k]
            ok = np.isfinite(i_k)
            peak[name] = float(np.max(np.abs(i_k[ok]))) if ok.any() else math.nan
            rms[name] = float(np.sqrt(np.mean(i_k[ok] ** 2))) if ok.any() else math.nan
            if data.voltages is not None and k < data.voltages.values.shape[1] \
                    and len(cur.t) > 1:
                v_k = np.interp(cur.t, data.voltages.t, data.voltages.values[:, k])
                power = np.nan_to_num(v_k * i_k)
                energy += float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(cur.t)))
    return RunSummary(
        duration_s=duration, steps=int(round(advance / STEP_ANGLE)),
        rotor_advance_rad=advance, mean_speed_rad_s=speed,
        mean_speed_rpm=speed * 60.0 / (2.0 * math.pi), peak_current_a=peak,
        rms_current_a=rms, energy_j=energy, messages=messages, time_source=data.time_source)


def summarize_bag(path: Path | str) -> RunSummary:
    """Load the bag at ``path`` and return its run summary."""
    with BagReader(path) as bag:
        count = bag.message_count
    return summarize(load_run(path), messages=count)
