"""A hand with a continuous joint (Pinocchio: nq = 2, nv = 1 for it) loads and grasps.

Its configuration is the joint angle; the contact Jacobian is checked against central
differences of the contact point carried by the link's placement (the placements and the
Jacobian are different computations).
"""

from __future__ import annotations

import numpy as np

import prehensile as ph

URDF = """<?xml version="1.0"?>
<robot name="spinner">
  <link name="base"/>
  <link name="arm"><collision><geometry><box size="0.1 0.01 0.01"/></geometry></collision></link>
  <link name="tip"><collision><geometry><sphere radius="0.005"/></geometry></collision></link>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit effort="1" velocity="1"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="arm"/><child link="tip"/><origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.05" upper="0.05" effort="1" velocity="1"/>
  </joint>
</robot>
"""
#: Central-difference step (rad, m) and the agreement asked of J (its error is O(step²)).
STEP = 1e-6
J_ATOL = 1e-8


def test_continuous_joint_hand_grasps_with_the_jacobian_of_its_motion(tmp_path):
    path = tmp_path / "spinner.urdf"
    path.write_text(URDF)
    hand = ph.load_hand(path)
    assert hand.nq == 2
    q = np.array([0.7, 0.02])
    local = np.array([0.0, 0.005, 0.0])  # on the tip, off its origin

    def point(z: np.ndarray) -> np.ndarray:
        T = hand.link_placement(z, "tip")
        return T[:3, :3] @ local + T[:3, 3]

    contact = ph.Contact(point(q), [0.0, -1.0, 0.0], friction=0.5, link="tip")
    g = hand.grasp(q, [contact])
    fd = np.column_stack(
        [(point(q + STEP * e) - point(q - STEP * e)) / (2 * STEP) for e in np.eye(2)]
    )
    assert np.allclose(g.J, fd, atol=J_ATOL), (g.J, fd)
    # a full turn of the continuous joint is the same configuration
    g2 = hand.grasp(q + np.array([2 * np.pi, 0.0]), [contact])
    assert np.allclose(g2.J, g.J, atol=1e-12)
