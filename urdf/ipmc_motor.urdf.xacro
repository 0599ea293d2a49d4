<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- The paper_stepping motor of ipmc_motor_ros, made from its model (ipmc-motor urdf, its xacro option): include it and call <xacro:ipmc_motor prefix="m1_" parent="base_link"><origin xyz="0 0 0"/></xacro:ipmc_motor>; ros2_control="true" adds the topic_based_ros2_control block. -->
  <xacro:macro name="ipmc_motor" params="prefix:='' parent *origin ros2_control:=false joint_commands_topic:=joint_commands joint_states_topic:=joint_states plugin:=topic_based_ros2_control/TopicBasedSystem">
    <joint name="${prefix}mount_joint" type="fixed">
      <parent link="${parent}" />
      <child link="${prefix}motor" />
      <xacro:insert_block name="origin" />
    </joint>
    <material name="${prefix}ipmc_stator">
      <color rgba="0.55 0.55 0.6 1" />
    </material>
    <material name="${prefix}ipmc_strip">
      <color rgba="0.85 0.7 0.2 1" />
    </material>
    <material name="${prefix}ipmc_rotor">
      <color rgba="0.25 0.45 0.8 1" />
    </material>
    <link name="${prefix}motor" />
    <link name="${prefix}stator">
      <visual name="strip_1">
        <origin xyz="0.0208513449 -0.00193377657 0" rpy="0 0 -3.0368729" />
        <geometry>
          <box size="0.037 0.00018 0.005" />
        </geometry>
        <material name="${prefix}ipmc_strip" />
      </visual>
      <visual name="clamp_1">
        <origin xyz="0.0402445219 0.000104528463 0" rpy="0 0 -3.0368729" />
        <geometry>
          <box size="0.002 0.00272 0.005" />
        </geometry>
        <material name="${prefix}ipmc_stator" />
      </visual>
      <visual name="strip_2">
        <origin xyz="-0.00193377657 -0.0208513449 0" rpy="0 0 1.67551608" />
        <geometry>
          <box size="0.037 0.00018 0.005" />
        </geometry>
        <material name="${prefix}ipmc_strip" />
      </visual>
      <visual name="clamp_2">
        <origin xyz="0.000104528463 -0.0402445219 0" rpy="0 0 1.67551608" />
        <geometry>
          <box size="0.002 0.00272 0.005" />
        </geometry>
        <material name="${prefix}ipmc_stator" />
      </visual>
      <visual name="strip_3">
        <origin xyz="-0.0208513449 0.00193377657 0" rpy="0 0 0.104719755" />
        <geometry>
          <box size="0.037 0.00018 0.005" />
        </geometry>
        <material name="${prefix}ipmc_strip" />
      </visual>
      <visual name="clamp_3">
        <origin xyz="-0.0402445219 -0.000104528463 0" rpy="0 0 0.104719755" />
        <geometry>
          <box size="0.002 0.00272 0.005" />
        </geometry>
        <material name="${prefix}ipmc_stator" />
      </visual>
      <visual name="strip_4">
        <origin xyz="0.00193377657 0.0208513449 0" rpy="0 0 -1.46607657" />
        <geometry>
          <box size="0.037 0.00018 0.005" />
        </geometry>
        <material name="${prefix}ipmc_strip" />
      </visual>
      <visual name="clamp_4">
        <origin xyz="-0.000104528463 0.0402445219 0" rpy="0 0 -1.46607657" />
        <geometry>
          <box size="0.002 0.00272 0.005" />
        </geometry>
        <material name="${prefix}ipmc_stator" />
      </visual>
    </link>
    <joint name="${prefix}stator_joint" type="fixed">
      <parent link="${prefix}motor" />
      <child link="${prefix}stator" />
      <origin xyz="0 0 0" rpy="0 0 0" />
    </joint>
    <link name="${prefix}rotor">
      <inertial>
        <origin xyz="0 0 0" rpy="0 0 0" />
        <mass value="0.000172930243" />
        <inertia ixx="8.07191458e-10" ixy="0" ixz="0" iyy="1.73985621e-09" iyz="0" izz="1.13478402e-09" />
      </inertial>
      <visual name="hub">
        <origin xyz="0 0 0" rpy="0 0 0" />
        <geometry>
          <cylinder radius="0.0018" length="0.007" />
        </geometry>
        <material name="${prefix}ipmc_rotor" />
      </visual>
      <visual name="tooth_1">
        <origin xyz="0.00299833148 0 0" rpy="0 0 0" />
        <geometry>
          <box size="0.00300333705 0.002 0.007" />
        </geometry>
        <material name="${prefix}ipmc_rotor" />
      </visual>
      <visual name="tooth_2">
        <origin xyz="-0.00299833148 3.67189705e-19 0" rpy="0 0 3.14159265" />
        <geometry>
          <box size="0.00300333705 0.002 0.007" />
        </geometry>
        <material name="${prefix}ipmc_rotor" />
      </visual>
    </link>
    <joint name="${prefix}rotor_joint" type="continuous">
      <parent link="${prefix}motor" />
      <child link="${prefix}rotor" />
      <origin xyz="0 0 0" rpy="0 0 -0.678933079" />
      <axis xyz="0 0 1" />
      <dynamics damping="1e-06" friction="0" />
    </joint>
    <xacro:if value="${ros2_control}">
      <ros2_control name="${prefix}ipmc_motor" type="system">
        <hardware>
          <plugin>${plugin}</plugin>
          <param name="joint_commands_topic">${joint_commands_topic}</param>
          <param name="joint_states_topic">${joint_states_topic}</param>
          <param name="trigger_joint_command_threshold">-1</param>
        </hardware>
        <joint name="${prefix}rotor_joint">
          <command_interface name="position" />
          <command_interface name="velocity" />
          <state_interface name="position">
            <param name="initial_value">0</param>
          </state_interface>
          <state_interface name="velocity">
            <param name="initial_value">0</param>
          </state_interface>
          <state_interface name="effort" />
        </joint>
      </ros2_control>
    </xacro:if>
  </xacro:macro>
</robot>
