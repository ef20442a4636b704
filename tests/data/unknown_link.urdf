<?xml version="1.0"?>
<!-- Broken on purpose: finger_joint's child link is not defined. -->
<robot name="unknown_link">
  <link name="palm"/>
  <link name="finger"/>
  <joint name="finger_joint" type="prismatic">
    <parent link="palm"/>
    <child link="fingre"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
</robot>
