<?xml version="1.0"?>
<!-- Broken on purpose: the <joint> element is never closed. -->
<robot name="broken_xml">
  <link name="palm"/>
  <link name="finger"/>
  <joint name="finger_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
</robot>
