# Fig. 1-c of Bicchi (1995): a fully actuated planar hand (three 2-link fingers, 6 DoF) holding
# a disc through three frictional contacts at 120°. A planar grasp: 2-D points and normals.
name: planar_three_finger_disc
hand: planar_three_finger
q: [0.6, 0.85, 0.6, 0.85, 0.6, 0.85]
friction: 0.3
object_origin: [0.0, 0.0]
contacts:
  - link: finger_1_tip
    position: [-0.0922, 0.0141]
    normal: [0.9885, -0.1512]
  - link: finger_2_tip
    position: [0.0339, -0.0869]
    normal: [-0.3634, 0.9316]
  - link: finger_3_tip
    position: [0.0583, 0.0728]
    normal: [-0.6251, -0.7806]
