"""The QoS profiles of the nodes' own topics (one place; the bags keep their recorded QoS)."""

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: Command and diagnostics topics, and every subscription: reliable, 10 deep.
RELIABLE_10 = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: The published state (what a recorder takes): reliable, 1000 deep. A reliable writer
#: drops from its history what a slower reader has not acknowledged yet: 10 deep lost
#: 481 of 54,361 messages at real_time_factor 5 on a loaded machine, 1000 (2 s of a topic
#: at 5x) lost none (benchmarks/bench_recorder_soak.py).
STATE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: The MarkerArray: 2 deep (a viewer wants the newest; old markers are worthless).
MARKERS = QoSProfile(depth=2)
#: robot_description: latched (transient local, 1 deep), as robot_state_publisher has it.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
