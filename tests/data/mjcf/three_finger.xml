<!-- A three-finger hand in MJCF (prehensile's tests: tests/test_mjcf.py), angles in radians and
     Euler angles in the sequence zyx (about the moving axes). What it exercises: nested default
     classes with childclass on bodies and on a <frame>, class= on geoms, fromto capsules
     inherited from a class, a box placed by pos and quat from a class, orientations given by
     euler, axisangle, xyaxes and zaxis, a visual-only mesh with a scale, a collision-only geom
     (group 3), two joints in one body (finger 1: abduction then flexion; finger 3: a slide then
     a hinge), hinges with ref and with an anchor off the body origin, an unlimited hinge,
     distal joints coupled to the flexion by <equality><joint> with an offset, and effort limits
     from a position actuator's forcerange, a motor's ctrlrange x gear and a general
     actuator's gain. -->
<mujoco model="three_finger">
  <compiler angle="radian" eulerseq="zyx" meshdir="meshes"/>
  <asset>
    <mesh name="palm_shell" file="palm_shell.obj" scale="1 1 0.5"/>
    <material name="steel" rgba="0.7 0.7 0.75 1"/>
  </asset>
  <default>
    <geom material="steel"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
    <default class="finger">
      <joint axis="1 0 0" range="-0.3 1.3"/>
      <geom type="capsule" size="0.007" fromto="0 0 0 0 0 0.045"/>
      <default class="tip">
        <joint range="0 1.1" ref="0.2" pos="0 0.002 0"/>
        <geom fromto="0 0 0 0 0 0.03" size="0.006"/>
      </default>
    </default>
    <default class="pad">
      <geom type="box" size="0.006 0.003 0.008" pos="0 -0.006 0.02"
            quat="0.9950041652780258 0.09983341664682815 0 0"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="palm" pos="0.02 0.01 0.08" euler="0.3 -0.2 0.1">
      <geom name="palm_disc" type="cylinder" size="0.05 0.01"/>
      <geom name="palm_shell" class="visual" type="mesh" mesh="palm_shell" pos="0 0 0.01"
            zaxis="0.1 0 1"/>
      <geom name="palm_guard" type="box" size="0.01 0.01 0.004" pos="0 0 -0.012"
            xyaxes="0.6 0.8 0 -0.8 0.6 0" group="3"/>
      <body name="finger_1_base" pos="0 0.04 0.01" childclass="finger">
        <joint name="finger_1_abduction" axis="0 1 0" range="-0.25 0.25"/>
        <joint name="finger_1_flex"/>
        <geom name="finger_1_link"/>
        <body name="finger_1_tip" childclass="tip" pos="0 0 0.045">
          <joint name="finger_1_distal"/>
          <geom name="finger_1_tip_link"/>
          <geom name="finger_1_pad" class="pad"/>
        </body>
      </body>
      <frame axisangle="0 0 1 2.0943951023931953" childclass="finger">
        <body name="finger_2_base" pos="0 0.04 0.01">
          <joint name="finger_2_flex"/>
          <geom name="finger_2_link"/>
          <body name="finger_2_tip" childclass="tip" pos="0 0 0.045">
            <joint name="finger_2_distal"/>
            <geom name="finger_2_tip_link"/>
            <geom name="finger_2_pad" class="pad"/>
          </body>
        </body>
      </frame>
      <body name="finger_3_base" pos="0.034641016151377546 -0.02 0.01" childclass="finger"
            xyaxes="-0.5 -0.8660254037844386 0 0.8660254037844386 -0.5 0">
        <joint name="finger_3_slide" type="slide" axis="0 1 0" range="-0.01 0.015" ref="0.004"/>
        <joint name="finger_3_flex" pos="0 0 0.003"/>
        <geom name="finger_3_link"/>
        <body name="finger_3_tip" childclass="tip" pos="0 0 0.045">
          <joint name="finger_3_distal" limited="false"/>
          <geom name="finger_3_tip_link"/>
          <geom name="finger_3_pad" class="pad"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="finger_1_distal" joint2="finger_1_flex" polycoef="0.05 0.8 0 0 0"/>
    <joint joint1="finger_2_distal" joint2="finger_2_flex" polycoef="0 0.8 0 0 0"/>
  </equality>
  <actuator>
    <position name="finger_1" joint="finger_1_flex" kp="5" forcerange="-1.5 1.5"/>
    <motor name="finger_2" joint="finger_2_flex" gear="0.5" ctrlrange="-2 3"/>
    <general name="finger_3" joint="finger_3_flex" ctrlrange="0 1" gainprm="4"/>
  </actuator>
</mujoco>
