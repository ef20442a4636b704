<?xml version="1.0"?>
<!-- Broken on purpose: a revolute joint without <limit>. -->
<robot name="missing_limit">
  <link name="palm"/>
  <link name="finger"/>
  <joint name="finger_joint" type="revolute">
    <parent link="palm"/>
    <child link="finger"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
