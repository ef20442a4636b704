# Example 6 of Bicchi (1995) at θ = 60°: the star gripper (three coupled prismatic fingers,
# one actuated DoF) on a triangular prism of unit side, fingers at the middle of the faces.
# In the gripper's frame the fingers sit at 90°, 210° and 330°; the object is turned by −θ.
# Contacts at a = 1/(2√3) = 0.288675 m from the centre, so q = 0.8 − a (travel from r = 0.8).
name: star_gripper_example6_theta60
hand: star_gripper
q: [0.511324865]
friction: 1.0            # 45° cones: α = √2/2
contacts:
  - link: finger_1_tip
    position: [0.0, 0.288675135, 0.0]
    normal: [0.0, -1.0, 0.0]
  - link: finger_2_tip
    position: [-0.25, -0.144337567, 0.0]
    normal: [0.866025404, 0.5, 0.0]
  - link: finger_3_tip
    position: [0.25, -0.144337567, 0.0]
    normal: [-0.866025404, 0.5, 0.0]
object:
  shape: convex_hull     # unit-side equilateral prism, 0.3 m long
  vertices:
    - [0.0, -0.577350269, -0.15]
    - [0.5, 0.288675135, -0.15]
    - [-0.5, 0.288675135, -0.15]
    - [0.0, -0.577350269, 0.15]
    - [0.5, 0.288675135, 0.15]
    - [-0.5, 0.288675135, 0.15]
quality: {f_min: 0.1, f_max: 100.0, kappa: 1.0e-5}
