<?xml version="1.0"?>
<!-- Broken on purpose: finger_joint mimics a joint that does not exist. -->
<robot name="mimic_unknown_joint">
  <link name="palm"/>
  <link name="finger"/>
  <link name="thumb"/>
  <joint name="thumb_joint" type="prismatic">
    <parent link="palm"/>
    <child link="thumb"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <joint name="finger_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
    <mimic joint="no_such_joint"/>
  </joint>
</robot>
