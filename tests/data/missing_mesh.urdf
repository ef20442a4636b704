<?xml version="1.0"?>
<!-- Broken on purpose: the finger's collision mesh does not exist. -->
<robot name="missing_mesh">
  <link name="palm">
    <visual><geometry><box size="0.1 0.1 0.02"/></geometry></visual>
  </link>
  <link name="finger">
    <visual><geometry><box size="0.01 0.01 0.05"/></geometry></visual>
    <collision><geometry><mesh filename="meshes/no_such_finger.stl"/></geometry></collision>
  </link>
  <joint name="finger_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
</robot>
