<?xml version="1.0"?>
<!-- Star-shaped gripper of Bicchi (1995), Example 6: three prismatic fingers at 90, 210 and 330 deg about z, in the z = 0 plane, closing towards the centre. finger_2/3 mimic finger_1: one actuated DoF q = closing travel (m); the fingertip surface (link origin) starts at radius 0.8 and reaches 0.8 - q. -->
<robot name="star_gripper">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="palm">
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="1.0" length="0.05"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="1.0" length="0.05"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.25" ixy="0" ixz="0" iyy="0.25" iyz="0" izz="0.25"/>
    </inertial>
  </link>
  <link name="finger_1_tip">
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.1 0.1"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.1 0.1"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="finger_1_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_1_tip"/>
    <origin xyz="0 0.8 0" rpy="0 0 1.570796326794897"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.75" effort="100" velocity="0.5"/>
  </joint>
  <link name="finger_2_tip">
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.1 0.1"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.1 0.1"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="finger_2_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_2_tip"/>
    <origin xyz="-0.692820323027551 -0.4 0" rpy="0 0 3.665191429188092"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.75" effort="100" velocity="0.5"/>
    <mimic joint="finger_1_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="finger_3_tip">
    <visual>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.1 0.1"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.4 0.1 0.1"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="finger_3_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_3_tip"/>
    <origin xyz="0.692820323027551 -0.4 0" rpy="0 0 5.759586531581287"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.75" effort="100" velocity="0.5"/>
    <mimic joint="finger_1_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
