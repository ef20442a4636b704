# The Allegro right hand (example-robot-data, 16 DoF) holding an 8.6 cm ball with its four
# fingertips. q was found by closing the hand from a fingertip pre-shape onto the ball
# (Hand.close); the contact points and normals are found on the ball from the links alone.
name: allegro_sphere
hand: allegro_right
q:
  joint_0.0: 0.0
  joint_1.0: 0.32941
  joint_2.0: 1.19941
  joint_3.0: 0.89941
  joint_4.0: 0.0
  joint_5.0: 0.15847
  joint_6.0: 1.02847
  joint_7.0: 0.72847
  joint_8.0: 0.0
  joint_9.0: 0.32941
  joint_10.0: 1.19941
  joint_11.0: 0.89941
  joint_12.0: 1.1727
  joint_13.0: 0.4127
  joint_14.0: 0.6627
  joint_15.0: 0.3927
friction: 0.5
object:
  shape: sphere
  radius: 0.043
  position: [0.088, 0.0, 0.024]
contacts:
  - link: link_3.0_tip
  - link: link_7.0_tip
  - link: link_11.0_tip
  - link: link_15.0_tip
