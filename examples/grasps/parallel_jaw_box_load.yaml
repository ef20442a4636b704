# The parallel jaw of parallel_jaw_box.yaml holding a 2 kg box by friction, gravity along the
# pads (−z). Each pad carries half the weight tangentially, so it must press
# f_min + m g / (2 μ) along its normal, and the one DoF pushes both pads: τ = 2 f_n ≤ 50 N
# (the URDF's effort limit). The capacity is μ (τmax − 2 f_min) = 0.6 × 49.8 = 29.88 N of
# weight along the pads, 1.52 times this box's; turned so that gravity also pushes one pad
# away (tan of its angle to the pads = μ), the box is held only up to 1.3 times.
name: parallel_jaw_box_load
hand: parallel_jaw
q: [0.07]
friction: 0.6
model: soft_finger
torsional_friction: 0.005
contacts:
  - link: left_jaw
    position: [-0.03, 0.0, 0.0]
    normal: [1.0, 0.0, 0.0]
  - link: right_jaw
    position: [0.03, 0.0, 0.0]
    normal: [-1.0, 0.0, 0.0]
object:
  shape: box
  size: [0.06, 0.04, 0.04]
load:
  mass: 2.0                   # kg, its centre of mass at the box's centre (the object origin)
  gravity: [0.0, 0.0, -9.80665]
  gravity_directions: 64      # the capacity with the box in 64 orientations as well
