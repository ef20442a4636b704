<?xml version="1.0"?>
<!-- A one-joint hand: Pinocchio returns 6-vectors, not 6 x 1 matrices, for its frame Jacobians. -->
<robot name="one_joint">
  <link name="base"/>
  <link name="tip"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="tip"/>
    <origin xyz="0 0 0.1"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
