"""The live view's plottable channels: JSON messages shaped as sim_node's ROS messages.

``/joint_states`` and ``/actuator_states`` as sensor_msgs/JointState, the three
per-actuator arrays as std_msgs/Float64MultiArray, with the fields :mod:`..state_fields`
names; a message path such as ``/actuator_currents.data[0]`` reads the same in a live run
as in a bag. Pure: dicts and JSON schemas, no foxglove and no ROS.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..model.state_fields import (
    ACTUATOR_DIM_LABEL,
    ACTUATOR_FIELDS,
    ARRAY_TOPICS,
    ROTOR_FIELDS,
    ROTOR_JOINT,
)

#: The topic of the 3D scene (foxglove.SceneUpdate); bags carry ``/visualization`` instead.
SCENE_TOPIC = '/scene'
#: The client-publish topic: a JSON object of parameter values, as a setParameters.
SET_TOPIC = '/live/set_parameters'

_NUMBERS = {'type': 'array', 'items': {'type': 'number'}}
_HEADER = {'type': 'object', 'properties': {
    'stamp': {'type': 'object', 'properties': {'sec': {'type': 'integer'},
                                               'nanosec': {'type': 'integer'}}},
    'frame_id': {'type': 'string'}}}
#: JSON schema of a JointState-shaped message.
JOINT_STATE_SCHEMA = {'title': 'sensor_msgs/JointState (JSON)', 'type': 'object',
                      'properties': {'header': _HEADER,
                                     'name': {'type': 'array', 'items': {'type': 'string'}},
                                     'position': _NUMBERS, 'velocity': _NUMBERS,
                                     'effort': _NUMBERS}}
#: JSON schema of a Float64MultiArray-shaped message.
ARRAY_SCHEMA = {'title': 'std_msgs/Float64MultiArray (JSON)', 'type': 'object',
                'properties': {'layout': {'type': 'object'}, 'data': _NUMBERS}}

#: topic -> (schema name, JSON schema) of every plottable channel.
CHANNELS = {'/joint_states': ('ipmc_motor_ros.JointState', JOINT_STATE_SCHEMA),
            '/actuator_states': ('ipmc_motor_ros.JointState', JOINT_STATE_SCHEMA),
            **{f'/{t}': ('ipmc_motor_ros.Float64MultiArray', ARRAY_SCHEMA)
               for t in ARRAY_TOPICS}}


def _stamp(t_s: float) -> dict[str, int]:
    sec = math.floor(t_s)
    return {'sec': int(sec), 'nanosec': min(int(round((t_s - sec) * 1e9)), 999_999_999)}


def _values(x: Any) -> list[float]:
    a = np.asarray(x, dtype=float).reshape(-1)
    if not np.all(np.isfinite(a)):
        raise ValueError(f'a state value is not finite: {a.tolist()}')
    return a.tolist()


def state_messages(state: Any, actuator_names: Sequence[str], stamp_s: float,
                   joint_name: str = ROTOR_JOINT) -> dict[str, dict[str, Any]]:
    """Return topic -> JSON message of ``state`` (a MotorState), stamped ``stamp_s``.

    ValueError when a value is not finite (never published, as the ROS side).
    """
    header = {'stamp': _stamp(stamp_s), 'frame_id': ''}
    n = len(actuator_names)
    out = {'/joint_states': {'header': header, 'name': [joint_name],
                             **{f: _values(getattr(state, a)) for f, a in ROTOR_FIELDS.items()}},
           '/actuator_states': {'header': header, 'name': list(actuator_names),
                                **{f: _values(getattr(state, a))
                                   for f, a in ACTUATOR_FIELDS.items()}}}
    layout = {'dim': [{'label': ACTUATOR_DIM_LABEL, 'size': n, 'stride': n}],
              'data_offset': 0}
    for topic, attr in ARRAY_TOPICS.items():
        out[f'/{topic}'] = {'layout': layout, 'data': _values(getattr(state, attr))}
    return out

