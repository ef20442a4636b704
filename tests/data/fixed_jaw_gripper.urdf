<?xml version="1.0"?>
<!-- A one-DoF gripper whose jaw closes against a fixed one (a vice), in the z = 0 plane.
     The palm is a slab whose top face is the plane y = 0 (x in [-0.08, 0.08], z in [-0.02, 0.02]).
     The fixed jaw, welded to the palm, has its inner face on the plane x = -0.05 (y in [0, 0.06],
     z in [-0.02, 0.02]). The moving jaw slides along -x: q is its travel (m), its inner face is
     on the plane x = 0.07 - q (same y and z extent), q in [0, 0.11]. -->
<robot name="fixed_jaw_gripper">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <link name="palm">
    <visual>
      <origin xyz="0 -0.01 0"/>
      <geometry><box size="0.16 0.02 0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 -0.01 0"/>
      <geometry><box size="0.16 0.02 0.04"/></geometry>
    </collision>
  </link>
  <link name="fixed_jaw">
    <visual>
      <origin xyz="-0.005 0.03 0"/>
      <geometry><box size="0.01 0.06 0.04"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0.03 0"/>
      <geometry><box size="0.01 0.06 0.04"/></geometry>
    </collision>
  </link>
  <link name="moving_jaw">
    <visual>
      <origin xyz="0.005 0.03 0"/>
      <geometry><box size="0.01 0.06 0.04"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.005 0.03 0"/>
      <geometry><box size="0.01 0.06 0.04"/></geometry>
    </collision>
    <inertial>
      <mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/>
    </inertial>
  </link>
  <joint name="fixed_jaw_weld" type="fixed">
    <parent link="palm"/>
    <child link="fixed_jaw"/>
    <origin xyz="-0.05 0 0"/>
  </joint>
  <joint name="jaw_joint" type="prismatic">
    <parent link="palm"/>
    <child link="moving_jaw"/>
    <origin xyz="0.07 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.11" effort="50" velocity="0.2"/>
  </joint>
</robot>
