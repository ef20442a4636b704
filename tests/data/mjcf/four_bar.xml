<!-- A four-bar linkage gripper jaw in MJCF (prehensile's tests/test_mjcf.py): crank and rocker
     hinge on the base, the coupler hinges on the crank and is pinned to the rocker by an
     <equality><connect>, which closes the loop coupler -> crank -> base -> rocker. MuJoCo
     simulates it; a URDF (a tree) cannot hold it, so prehensile refuses it, naming the loop. -->
<mujoco model="four_bar">
  <worldbody>
    <body name="base">
      <geom type="box" size="0.03 0.01 0.005"/>
      <body name="crank" pos="-0.02 0 0">
        <joint name="crank_joint" axis="0 1 0" range="-30 30"/>
        <geom type="capsule" size="0.004" fromto="0 0 0 0 0 0.04"/>
        <body name="coupler" pos="0 0 0.04">
          <joint name="coupler_joint" axis="0 1 0" range="-60 60"/>
          <geom type="capsule" size="0.004" fromto="0 0 0 0.04 0 0"/>
        </body>
      </body>
      <body name="rocker" pos="0.02 0 0">
        <joint name="rocker_joint" axis="0 1 0" range="-30 30"/>
        <geom type="capsule" size="0.004" fromto="0 0 0 0 0 0.04"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="pin" body1="coupler" body2="rocker" anchor="0.04 0 0"/>
  </equality>
</mujoco>
