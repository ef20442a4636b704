<?xml version="1.0"?>
<!-- Planar three-fingered hand (Bicchi 1995, Fig. 1-c): three 2-link fingers (0.10 m + 0.08 m) based at radius 0.15 at 90, 210 and 330 deg, z-axis revolute joints, all in the z = 0 plane, fully actuated (6 DoF). At q = 0 each finger is straight and tangent to the base circle; positive angles curl it towards the centre. finger_i_tip is the fingertip sphere centre. -->
<robot name="planar_three_finger">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="palm">
    <visual>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.17" length="0.02"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.17" length="0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="finger_1_proximal">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.1 0.02 0.02"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.1 0.02 0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
  </link>
  <link name="finger_1_distal">
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.018 0.018"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.018 0.018"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <link name="finger_1_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="finger_1_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="finger_1_proximal"/>
    <origin xyz="0 0.15 0" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="1.5" effort="5" velocity="2"/>
  </joint>
  <joint name="finger_1_distal_joint" type="revolute">
    <parent link="finger_1_proximal"/>
    <child link="finger_1_distal"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="1.8" effort="5" velocity="2"/>
  </joint>
  <joint name="finger_1_tip_joint" type="fixed">
    <parent link="finger_1_distal"/>
    <child link="finger_1_tip"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
  <link name="finger_2_proximal">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.1 0.02 0.02"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.1 0.02 0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
  </link>
  <link name="finger_2_distal">
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.018 0.018"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.018 0.018"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <link name="finger_2_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="finger_2_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="finger_2_proximal"/>
    <origin xyz="-0.129903810567666 -0.075 0" rpy="0 0 -1.047197551196598"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="1.5" effort="5" velocity="2"/>
  </joint>
  <joint name="finger_2_distal_joint" type="revolute">
    <parent link="finger_2_proximal"/>
    <child link="finger_2_distal"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="1.8" effort="5" velocity="2"/>
  </joint>
  <joint name="finger_2_tip_joint" type="fixed">
    <parent link="finger_2_distal"/>
    <child link="finger_2_tip"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
  <link name="finger_3_proximal">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.1 0.02 0.02"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.1 0.02 0.02"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
  </link>
  <link name="finger_3_distal">
    <visual>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.018 0.018"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.08 0.018 0.018"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="3e-05" ixy="0" ixz="0" iyy="3e-05" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <link name="finger_3_tip">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="finger_3_proximal_joint" type="revolute">
    <parent link="palm"/>
    <child link="finger_3_proximal"/>
    <origin xyz="0.129903810567666 -0.075 0" rpy="0 0 1.047197551196597"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="1.5" effort="5" velocity="2"/>
  </joint>
  <joint name="finger_3_distal_joint" type="revolute">
    <parent link="finger_3_proximal"/>
    <child link="finger_3_distal"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="1.8" effort="5" velocity="2"/>
  </joint>
  <joint name="finger_3_tip_joint" type="fixed">
    <parent link="finger_3_distal"/>
    <child link="finger_3_tip"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
</robot>
