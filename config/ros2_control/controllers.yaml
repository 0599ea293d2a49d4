# controller_manager settings for the motor behind topic_based_ros2_control (the
# <ros2_control> block of `ipmc-motor urdf --ros2-control`): the bridge writes the
# trajectory controller's position commands to driver_node's joint_commands and reads
# sim_node's joint_states. Run the motor in its own namespace (namespace:=motor) and give
# the block those topics (--joint-commands-topic /motor/joint_commands
# --joint-states-topic /motor/joint_states), so that joint_state_broadcaster's
# /joint_states is not the sim's. driver_node: mode closed_loop, command position.
# rotor_joint is continuous: this controller shifts the rotor's angle by whole turns to
# within pi of a trajectory's first point, so keep the first point less than pi ahead (the
# motor turns one way, 90 deg a stage; later points may go on).
controller_manager:
  ros__parameters:
    update_rate: 100                      # Hz, the driver's control_rate
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    rotor_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

rotor_trajectory_controller:
  ros__parameters:
    joints: [rotor_joint]
    command_interfaces: [position]
    state_interfaces: [position, velocity]
    allow_partial_joints_goal: false
    # the motor turns one way, 90 deg a stage: a goal is reached within a stage's settling
    constraints:
      goal_time: 10.0                     # s after the trajectory's end
      rotor_joint:
        goal: 0.1                         # rad
