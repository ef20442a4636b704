# The one-DoF parallel jaw squeezing a 6 cm box between two soft fingertips. Two point
# contacts would leave the rotation about the jaw axis free (rank G = 5); the soft fingers'
# torsional friction resists it, so the grasp is force closure although the hand is defective.
name: parallel_jaw_box
hand: parallel_jaw
q: [0.07]                # each jaw travels 7 cm from x = ∓0.1 m to x = ∓0.03 m
friction: 0.6
model: soft_finger
torsional_friction: 0.005   # m: |m_n| ≤ 5 mm × f_n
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
