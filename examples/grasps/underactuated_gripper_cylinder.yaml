# The bundled underactuated gripper (each finger's distal joint coupled to its proximal one,
# two actuated DoF) pinching a cylinder between its fingertips: a planar grasp.
name: underactuated_gripper_cylinder
hand: underactuated_gripper
q: [0.5, 0.5]
friction: 0.5
object_origin: [0.0, 0.0797]
contacts:
  - link: left_tip
    position: [0.0208, 0.0797]
    normal: [-1.0, 0.0]
  - link: right_tip
    position: [-0.0208, 0.0797]
    normal: [1.0, 0.0]
