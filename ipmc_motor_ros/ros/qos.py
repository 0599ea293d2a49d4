"""The QoS profiles of the nodes' own topics (one place; the bags keep their recorded QoS)."""

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: State, command and diagnostics topics: reliable, 10 deep.
RELIABLE_10 = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: The MarkerArray: 2 deep (a viewer wants the newest; old markers are worthless).
MARKERS = QoSProfile(depth=2)
#: robot_description: latched (transient local, 1 deep), as robot_state_publisher has it.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
