"""Which state value goes into which field of which topic: once, for ROS and the live view.

``ros/conversions.py`` fills ROS messages from these tables and the live view
(:mod:`ipmc_motor_ros.live`) fills JSON messages of the same shape, so that a plot of
``/actuator_states.effort[2]`` means the same in a bag and in a live run. ROS-free.
"""

from __future__ import annotations

#: The rotor's joint (joint_states, encoder, the URDF).
ROTOR_JOINT = 'rotor_joint'

#: joint_states: JointState field -> MotorState attribute (one entry: the rotor).
ROTOR_FIELDS = {'position': 'rotor_angle_rad', 'velocity': 'rotor_speed_radps',
                'effort': 'rotor_torque_nm'}

#: actuator_states: JointState field -> MotorState attribute (one entry per actuator).
ACTUATOR_FIELDS = {'position': 'tip_deflection_m', 'velocity': 'tip_velocity_mps',
                   'effort': 'contact_force_n'}

#: The Float64MultiArray topics: topic -> MotorState attribute (one entry per actuator).
ARRAY_TOPICS = {'actuator_currents': 'current_a', 'actuator_curvatures': 'curvature_1pm',
                'actuator_voltages': 'input_voltage_v'}

#: The label of the one dimension of those arrays (the ros2_control forward-command layout).
ACTUATOR_DIM_LABEL = 'actuator'


def default_actuator_names(n: int) -> list[str]:
    """Return the shipped actuator names of an n-actuator motor: ipmc_1 ... ipmc_n."""
    return [f'ipmc_{k + 1}' for k in range(n)]
