# The Panda hand (example-robot-data; arm removed, the two fingers coupled by their mimic:
# one DoF) squeezing a 4 cm box between its finger pads, with soft-finger contacts: their
# torsional friction resists the rotation about the line between the pads.
name: panda_box
hand: panda_hand
q: [0.02]                 # each finger 2 cm from the centre
friction: 0.8
model: soft_finger
torsional_friction: 0.004
object:
  shape: box
  size: [0.03, 0.04, 0.03]
  position: [0.0, 0.0, 0.1]
contacts:
  - link: panda_leftfinger
  - link: panda_rightfinger
