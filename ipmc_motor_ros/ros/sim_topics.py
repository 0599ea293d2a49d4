"""sim_node's state topics: joint_states, the actuator arrays and states, the encoder.

:class:`StateTopics` creates the publishers on a node, turns one tick's state into its
messages (``conversions.py``) and publishes them with one stamp; :meth:`readers` says
who reads them, for the start hold (``start_hold.py``).
"""

from __future__ import annotations

from typing import Any, Sequence

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..model.errors import ModelError
from . import conversions as conv
from .qos import STATE

ARRAYS = ('actuator_currents', 'actuator_curvatures', 'actuator_voltages')


class StateTopics:
    """The publishers of sim_node's state, every tick."""

    def __init__(self, node: Any) -> None:
        self._node = node
        self.joint_states = node.create_publisher(JointState, 'joint_states', STATE)
        self.arrays = {t: node.create_publisher(Float64MultiArray, t, STATE) for t in ARRAYS}
        self.actuator_states = node.create_publisher(JointState, 'actuator_states', STATE)
        self.encoder = node.create_publisher(JointState, 'encoder', STATE)

    def publish(self, st: Any, stamp: Any, joint: str, names: Sequence[str],
                reading: Any, clock: Any, sim_time_s: float) -> str:
        """Publish state ``st`` stamped ``stamp``; ``reading``: the encoder's, or None.

        ``clock`` (a :class:`.sim_clock.SimClock`) ticks /clock to ``sim_time_s`` once the
        messages are made, before they go out.
        Return '' or, when a message cannot be made of the state, why (nothing published).
        """
        try:
            js = conv.rotor_joint_state(st, stamp, joint)
            arrays = conv.state_arrays(st, len(names))
            act = conv.actuator_joint_state(st, names, stamp)
            enc = None if reading is None else conv.encoder_joint_state(*reading, stamp, joint)
        except (ValueError, ModelError) as exc:
            return f'state not published: {exc}'
        clock.tick(sim_time_s)
        self.joint_states.publish(js)
        for topic, msg in arrays.items():
            self.arrays[topic].publish(msg)
        self.actuator_states.publish(act)
        if enc is not None:                       # (None: fault.encoder_dropout)
            self.encoder.publish(enc)
        return ''

    def readers(self, clock: Any = None) -> dict[str, tuple[set[str], bool]]:
        """Per topic (and /clock, when published): its readers' names, all matched."""
        pubs = {'joint_states': self.joint_states, 'actuator_states': self.actuator_states,
                'encoder': self.encoder, **self.arrays}
        if clock is not None:
            pubs['/clock'] = clock
        graph = {}
        for topic, pub in pubs.items():
            info = self._node.get_subscriptions_info_by_topic(pub.topic_name)
            graph[topic] = ({f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in info},
                            pub.get_subscription_count() >= len(info))
        return graph
