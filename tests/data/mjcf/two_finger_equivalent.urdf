<?xml version="1.0"?>
<!-- two_finger.xml written as a URDF by hand (prehensile's tests/test_mjcf.py compares grasps on
     the two). Each finger's link frame sits on its hinge axis (the MJCF body frame moved by the
     joint's pos, 0 0 -0.005), so the finger's box and the fixed joint of its tip are 0.005 higher
     than in the MJCF. Angles: 90° = 1.5707963267948966, 180° = 3.141592653589793,
     -20° = -0.3490658503988659, 45° = 0.7853981633974483 (rad). -->
<robot name="two_finger_equivalent">
  <link name="world"/>
  <link name="palm">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.04 0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.04 0.02"/></geometry></collision>
    <collision><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.04"/></geometry></collision>
  </link>
  <link name="left_finger">
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.016 0.02 0.06"/></geometry></collision>
  </link>
  <link name="left_tip">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <link name="right_finger">
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.016 0.02 0.06"/></geometry></collision>
  </link>
  <link name="right_tip">
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="palm_mount" type="fixed">
    <parent link="world"/>
    <child link="palm"/>
    <origin xyz="0.01 -0.02 0.1" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="left_joint" type="revolute">
    <parent link="palm"/>
    <child link="left_finger"/>
    <origin xyz="-0.04 0 0.005" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="2" velocity="1"/>
  </joint>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_finger"/>
    <child link="left_tip"/>
    <origin xyz="0 0 0.065" rpy="0 0 0"/>
  </joint>
  <joint name="right_joint" type="revolute">
    <parent link="palm"/>
    <child link="right_finger"/>
    <origin xyz="0.04 0 0.005" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="3" velocity="1"/>
    <mimic joint="left_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_finger"/>
    <child link="right_tip"/>
    <origin xyz="0 0 0.065" rpy="0 0 0"/>
  </joint>
</robot>
