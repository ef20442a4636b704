<!-- A two-finger gripper in MJCF (prehensile's tests: tests/test_mjcf.py). One motor closes both
     fingers: right_joint follows left_joint through an <equality><joint>. What it exercises:
     default classes (nested, childclass, class=), a geom pos and a joint pos inherited from a
     class, a quat on the top body, euler in degrees (the compiler's default unit), a fromto
     cylinder, hinges whose axis is off the body origin, effort limits from actuatorfrcrange and
     from a motor's ctrlrange x gear. two_finger_equivalent.urdf is the same hand written as a
     URDF by hand. -->
<mujoco model="two_finger">
  <compiler angle="degree"/>
  <default>
    <geom rgba="0.6 0.6 0.65 1"/>
    <default class="finger">
      <joint type="hinge" axis="0 1 0" pos="0 0 -0.005" range="-20 45" actuatorfrcrange="-3 3"/>
      <geom type="box" size="0.008 0.01 0.03" pos="0 0 0.03" rgba="0.2 0.4 0.8 1"/>
      <default class="pad">
        <geom type="sphere" size="0.01" pos="0 0 0" rgba="0.9 0.5 0.1 1"/>
      </default>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 1"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01"/>
    <body name="palm" pos="0.01 -0.02 0.1" quat="0.7071067811865476 0 0 0.7071067811865476">
      <geom name="palm_box" type="box" size="0.05 0.02 0.01"/>
      <geom name="mount" type="cylinder" size="0.01" fromto="0 0 -0.01 0 0 -0.05"/>
      <body name="left_finger" childclass="finger" pos="-0.04 0 0.01">
        <joint name="left_joint"/>
        <geom name="left_link"/>
        <body name="left_tip" pos="0 0 0.06">
          <geom name="left_pad" class="pad"/>
        </body>
      </body>
      <body name="right_finger" childclass="finger" pos="0.04 0 0.01" euler="0 0 180">
        <joint name="right_joint"/>
        <geom name="right_link"/>
        <body name="right_tip" pos="0 0 0.06">
          <geom name="right_pad" class="pad"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="right_joint" joint2="left_joint" polycoef="0 1 0 0 0"/>
  </equality>
  <actuator>
    <motor name="close" joint="left_joint" gear="2" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
