# The bundled underactuated gripper (each finger's distal joint coupled to its proximal one,
# two actuated DoF) pinching a 6 cm cylinder between its fingertips: a planar grasp.
name: underactuated_gripper_cylinder
hand: underactuated_gripper
q: [0.25, 0.25]
friction: 0.5
object_origin: [0.0, 0.10201]
contacts:
  - link: left_tip
    position: [-0.03118, 0.10201]
    normal: [1.0, 0.0]
  - link: right_tip
    position: [0.03118, 0.10201]
    normal: [-1.0, 0.0]
object:
  shape: cylinder
  radius: 0.03118
  length: 0.03
  position: [0.0, 0.10201, 0.0]
