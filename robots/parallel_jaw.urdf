<?xml version="1.0"?>
<!-- Parallel-jaw gripper (Bicchi 1995, Fig. 1-d): two jaws along x in the z = 0 plane, right_jaw mimics left_jaw: one actuated DoF q = closing travel of each jaw (m). A jaw's link origin is the centre of its inner face, at x = -/+(0.1 - q). -->
<robot name="parallel_jaw">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="palm">
    <visual>
      <origin xyz="0 -0.08 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.3 0.04 0.04"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.08 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.3 0.04 0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.08 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="left_jaw">
    <visual>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.1 0.04"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.1 0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <link name="right_jaw">
    <visual>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.1 0.04"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.1 0.04"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="left_jaw_joint" type="prismatic">
    <parent link="palm"/>
    <child link="left_jaw"/>
    <origin xyz="-0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.09" effort="50" velocity="0.2"/>
  </joint>
  <joint name="right_jaw_joint" type="prismatic">
    <parent link="palm"/>
    <child link="right_jaw"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.09" effort="50" velocity="0.2"/>
    <mimic joint="left_jaw_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
