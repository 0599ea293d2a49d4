"""The rclpy side of bags: QoS profile conversion and message-class import (needs rclpy).

Imported only by the recorder and replay nodes; :mod:`ipmc_motor_ros.bag` itself is
ROS-free.
"""

from __future__ import annotations

import importlib
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

from ..bag import metadata as md
from ..bag.errors import BagError
from ..bag.msgdefs import normalize_type


def _ns(duration: Any) -> int:
    ns = getattr(duration, 'nanoseconds', None)
    return md.INFINITE_NS if ns is None or ns >= md.INFINITE_NS else int(ns)


def qos_to_dict(qos: QoSProfile) -> dict[str, Any]:
    """Return an rclpy QoS profile as a rosbag2 (version 9) profile dictionary."""
    return md.qos_profile(
        history=qos.history.name.lower(), depth=qos.depth,
        reliability=qos.reliability.name.lower(), durability=qos.durability.name.lower(),
        deadline_ns=_ns(qos.deadline), lifespan_ns=_ns(qos.lifespan),
        liveliness=qos.liveliness.name.lower(),
        liveliness_lease_ns=_ns(qos.liveliness_lease_duration),
        avoid_ros_namespace_conventions=qos.avoid_ros_namespace_conventions)


def _policy(enum: Any, value: Any, default: Any) -> Any:
    if isinstance(value, int):
        try:
            return enum(value)
        except ValueError:
            return default
    try:
        member = enum[str(value).upper()]
    except KeyError:
        return default
    return default if member.name in ('UNKNOWN', 'SYSTEM_DEFAULT', 'BEST_AVAILABLE') else member


def _duration(value: Any) -> Duration | None:
    ns = md.duration_ns(value)
    return None if ns >= md.INFINITE_NS or ns <= 0 else Duration(nanoseconds=ns)


def dict_to_qos(profile: dict[str, Any] | None, depth: int = 10) -> QoSProfile:
    """Return the rclpy QoS for republishing what ``profile`` offered (history keep_last)."""
    profile = profile or {}
    qos = QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(int(profile.get('depth') or 0), depth),
        reliability=_policy(ReliabilityPolicy, profile.get('reliability'),
                            ReliabilityPolicy.RELIABLE),
        durability=_policy(DurabilityPolicy, profile.get('durability'),
                           DurabilityPolicy.VOLATILE),
        liveliness=_policy(LivelinessPolicy, profile.get('liveliness'),
                           LivelinessPolicy.AUTOMATIC),
    )
    for name in ('deadline', 'lifespan', 'liveliness_lease_duration'):
        value = _duration(profile.get(name))
        if value is not None:
            setattr(qos, name, value)
    return qos


def subscription_qos(offered: list[QoSProfile], depth: int) -> QoSProfile:
    """Return a subscription QoS compatible with every offered profile (as rosbag2 adapts)."""
    reliable = bool(offered) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = bool(offered) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def import_message(msgtype: str) -> type:
    """Return the Python class of ``pkg/msg/Type`` (raise :class:`BagError` if not installed)."""
    pkg, _, name = normalize_type(msgtype).split('/')
    try:
        module = importlib.import_module(f'{pkg}.msg')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise BagError(f'message type {msgtype} is not installed') from None
