# Example 6 of Bicchi (1995) at θ = 10°, outside the force-closure range 15° < θ < 105°:
# the one-DoF star gripper can squeeze only along J, and that squeeze leaves the cones.
# Gripper frame: fingers at 90°, 210°, 330°; the prism is turned by −θ. Contacts on the finger
# axes at a = 1/(2√3 sin(30° + θ)) = 0.449099 m from the centre, q = 0.8 − a.
name: star_gripper_example6_theta10
hand: star_gripper
q: [0.350901215]
friction: 1.0
contacts:
  - link: finger_1_tip
    position: [0.0, 0.449098785, 0.0]
    normal: [0.766044443, -0.64278761, 0.0]
  - link: finger_2_tip
    position: [-0.38893096, -0.224549393, 0.0]
    normal: [0.173648178, 0.984807753, 0.0]
  - link: finger_3_tip
    position: [0.38893096, -0.224549393, 0.0]
    normal: [-0.939692621, -0.342020143, 0.0]
object:
  shape: convex_hull
  vertices:
    - [0.44227596, -0.3711136, -0.15]
    - [0.10025582, 0.56857902, -0.15]
    - [-0.54253179, -0.19746542, -0.15]
    - [0.44227596, -0.3711136, 0.15]
    - [0.10025582, 0.56857902, 0.15]
    - [-0.54253179, -0.19746542, 0.15]
quality: {f_min: 0.1, f_max: 100.0, kappa: 1.0e-5}
