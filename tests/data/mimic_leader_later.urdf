<?xml version="1.0"?>
<!-- Test hand whose mimic joints come BEFORE their leaders in the kinematic tree (finger_a mimics
     finger_b, which is parsed later), plus a continuous wrist joint (nq != nv in Pinocchio).
     Pinocchio's own mimic support refuses this file; prehensile loads it through its coupling. -->
<robot name="mimic_leader_later">
  <link name="base">
    <visual><geometry><box size="0.1 0.1 0.02"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision>
  </link>
  <link name="palm">
    <visual><origin xyz="0 0 0.02"/><geometry><box size="0.12 0.04 0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.12 0.04 0.02"/></geometry></collision>
  </link>
  <link name="finger_a">
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.02 0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.02 0.06"/></geometry></collision>
  </link>
  <link name="finger_a_tip">
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.005" length="0.04"/></geometry></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.005" length="0.04"/></geometry></collision>
  </link>
  <link name="finger_b">
    <visual><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.02 0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><box size="0.01 0.02 0.06"/></geometry></collision>
  </link>
  <link name="finger_b_tip">
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.005" length="0.04"/></geometry></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.005" length="0.04"/></geometry></collision>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="base"/>
    <child link="palm"/>
    <origin xyz="0.01 0 0.02" rpy="0.1 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="finger_a_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_a"/>
    <origin xyz="-0.04 0 0.03"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.01" upper="0.05" effort="10" velocity="0.1"/>
    <mimic joint="finger_b_joint" multiplier="-1" offset="0.02"/>
  </joint>
  <joint name="finger_a_distal_joint" type="revolute">
    <parent link="finger_a"/>
    <child link="finger_a_tip"/>
    <origin xyz="0 0 0.06" rpy="0 0 0.3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.4" upper="0.4" effort="1" velocity="1"/>
    <mimic joint="finger_b_distal_joint" multiplier="0.5"/>
  </joint>
  <joint name="finger_b_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_b"/>
    <origin xyz="0.04 0 0.03"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <joint name="finger_b_distal_joint" type="revolute">
    <parent link="finger_b"/>
    <child link="finger_b_tip"/>
    <origin xyz="0 0 0.06"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
