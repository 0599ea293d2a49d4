"""What each node offers on the graph, for its ``--help``: topics and services with types.

Relative names resolve in the node's namespace, ``~/`` in the node's own. The graph each
node really has is recorded in ``test/nodes/data/node_graphs.json``; a test checks these
tables against it, so that ``--help`` says what ``ros2 node info`` shows.
"""

from __future__ import annotations

#: sim_node's topics: (direction, name, type and content)
SIM_TOPICS = (
    ('pub', 'joint_states', 'sensor_msgs/JointState: rotor_joint rad, rad/s, N m'),
    ('pub', 'actuator_currents', 'std_msgs/Float64MultiArray, A'),
    ('pub', 'actuator_curvatures', 'std_msgs/Float64MultiArray, 1/m'),
    ('pub', 'actuator_voltages', 'std_msgs/Float64MultiArray, V (applied)'),
    ('pub', 'actuator_states', 'sensor_msgs/JointState: tip deflection m, tip velocity m/s, '
     'contact force N'),
    ('pub', 'encoder', 'sensor_msgs/JointState: quantised rotor_joint angle, speed estimate'),
    ('pub', 'visualization', 'visualization_msgs/MarkerArray'),
    ('pub', 'robot_description', 'std_msgs/String: the URDF (transient local)'),
    ('pub', '/clock', 'rosgraph_msgs/Clock (when real_time_factor != 1)'),
    ('pub', '/diagnostics', 'diagnostic_msgs/DiagnosticArray, 1 Hz'),
    ('sub', 'phase_voltages', 'std_msgs/Float64MultiArray, N values, V'),
)
#: sim_node's services: (name, type, what it does)
SIM_SERVICES = (
    ('~/reset', 'std_srvs/Trigger', 'back to the initial state (the clock keeps running)'),
    ('~/pause', 'std_srvs/SetBool', 'true: pause the physics, false: resume'),
)

#: driver_node's topics
DRIVER_TOPICS = (
    ('pub', 'phase_voltages', 'std_msgs/Float64MultiArray, N values, V'),
    ('pub', '/diagnostics', 'diagnostic_msgs/DiagnosticArray, 1 Hz'),
    ('sub', 'velocity_command', 'std_msgs/Float64, rad/s'),
    ('sub', 'position_command', 'std_msgs/Float64, rad'),
    ('sub', 'encoder', 'sensor_msgs/JointState (closed_loop)'),
    ('sub', 'joint_commands', 'sensor_msgs/JointState: rotor_joint position (rad) or '
     'velocity (rad/s), as command says (topic_based_ros2_control)'),
    ('sub', 'joint_trajectory', 'trajectory_msgs/JointTrajectory for rotor_joint '
     '(closed_loop, command position)'),
    ('pub', '~/tracking_error', 'std_msgs/Float64: trajectory reference - encoder, rad, '
     'every control tick while following'),
)
#: driver_node's services
DRIVER_SERVICES = (
    ('~/enable', 'std_srvs/SetBool', 'false: 0 V (the open-loop phase stops); true: drive'),
)
