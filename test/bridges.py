"""A test client that behaves as topic_based_ros2_control's hardware interface does.

Read from its source (PickNikRobotics/topic_based_ros2_control, ``TopicBasedSystem``):
``read()`` takes the newest JointState from ``joint_states_topic`` (SensorDataQoS: best
effort, depth 5) into the state interfaces (position; velocity and effort when the message
has them); ``write()`` publishes on ``joint_commands_topic`` (``QoS(1)``: reliable, volatile,
depth 1) a JointState naming the joints with one array per *command interface* the joint
declares (position and velocity for the motor's block), stamped now, but only when the
position command differs from the position state by more than
``trigger_joint_command_threshold`` (default 1e-5; the motor's block gives -1: always).
Commands and states start at the state interfaces' ``initial_value``.
"""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import JointState

#: rclcpp::QoS(1): keep last 1, reliable, volatile.
COMMAND_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)


class TopicBasedBridge:
    """One joint's command and state interfaces, exchanged as the bridge exchanges them."""

    def __init__(self, node, joint: str, commands_topic: str, states_topic: str, *,
                 command_interfaces=('position', 'velocity'), threshold: float = 1e-5,
                 initial_position: float = 0.0):
        self.node, self.joint, self.interfaces = node, joint, tuple(command_interfaces)
        self.threshold = threshold
        self.state = {'position': initial_position, 'velocity': 0.0, 'effort': 0.0}
        self.command = {'position': initial_position, 'velocity': 0.0, 'effort': 0.0}
        self.latest = None
        self.published = 0
        self.pub = node.create_publisher(JointState, commands_topic, COMMAND_QOS)
        node.create_subscription(JointState, states_topic, self._on_state,
                                 qos_profile_sensor_data)

    def _on_state(self, msg) -> None:
        self.latest = msg

    def read(self) -> None:
        """Copy the newest joint state into the state interfaces."""
        m = self.latest
        if m is None or self.joint not in m.name:
            return
        i = list(m.name).index(self.joint)
        self.state['position'] = m.position[i]
        if len(m.velocity):
            self.state['velocity'] = m.velocity[i]
        if len(m.effort):
            self.state['effort'] = m.effort[i]

    def write(self) -> bool:
        """Publish the commands (unless the position is within the threshold); True if sent."""
        if abs(self.state['position'] - self.command['position']) <= self.threshold:
            return False
        msg = JointState(name=[self.joint])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        for iface in self.interfaces:
            getattr(msg, iface).append(self.command[iface])
        self.pub.publish(msg)
        self.published += 1
        return True

    def cycle(self) -> bool:
        """One controller-manager cycle: read, (the controllers update), write."""
        self.read()
        return self.write()
