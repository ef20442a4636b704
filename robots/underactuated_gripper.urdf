<?xml version="1.0"?>
<!-- Underactuated two-finger gripper in the z = 0 plane: each finger has a proximal (0.06 m) and a distal (0.05 m) revolute joint, the distal one coupled to the proximal one by mimic (q_distal = 0.6 q_proximal + 0.1): 2 actuated DoF. Fingers point along +y from x = -/+0.07; positive angles close them. -->
<robot name="underactuated_gripper">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="palm">
    <visual>
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.03 0.03"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.03 0.03"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.015 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="left_proximal">
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.016 0.016"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.016 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/>
    </inertial>
  </link>
  <link name="left_distal">
    <visual>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 0.014 0.014"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 0.014 0.014"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <link name="left_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="left_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="left_proximal"/>
    <origin xyz="-0.07 0 0" rpy="0 0 1.570796326794897"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.2" upper="0.8" effort="5" velocity="2"/>
  </joint>
  <joint name="left_distal_joint" type="revolute">
    <parent link="left_proximal"/>
    <child link="left_distal"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.5" effort="5" velocity="2"/>
    <mimic joint="left_proximal_joint" multiplier="0.6" offset="0.1"/>
  </joint>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_distal"/>
    <child link="left_tip"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_proximal">
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.016 0.016"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.016 0.016"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/>
    </inertial>
  </link>
  <link name="right_distal">
    <visual>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 0.014 0.014"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 0.014 0.014"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/>
    </inertial>
  </link>
  <link name="right_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.008"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="right_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="right_proximal"/>
    <origin xyz="0.07 0 0" rpy="0 0 1.570796326794897"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.8" effort="5" velocity="2"/>
  </joint>
  <joint name="right_distal_joint" type="revolute">
    <parent link="right_proximal"/>
    <child link="right_distal"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.5" effort="5" velocity="2"/>
    <mimic joint="right_proximal_joint" multiplier="0.6" offset="0.1"/>
  </joint>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_distal"/>
    <child link="right_tip"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
</robot>
