"""The parallel jaw of the grip's and the capacity's closed forms (the ``jaw`` fixture).

The bundled URDF at q = 0.06: pads at x = ∓0.04 with normals ±e_x and friction MU, a load of
MASS under gravity GRAVITY in the pads' plane.
"""

from __future__ import annotations

import prehensile as ph

#: The grip's least normal force (the default settings').
F_MIN = ph.GripSettings().min_normal_force
#: Friction coefficient at both pads.
MU = 0.5
#: The object's mass (kg) and the size of gravity (m/s²).
MASS = 0.3
GRAVITY = 9.81


def parallel_jaw_grasp() -> ph.Grasp:
    """The jaw's grasp: pads at x = ∓0.04, normals ±e_x, friction MU, q = 0.06."""
    hand = ph.load_hand("parallel_jaw")
    contacts = [
        ph.Contact([-0.04, 0, 0], [1, 0, 0], friction=MU, link="left_jaw"),
        ph.Contact([0.04, 0, 0], [-1, 0, 0], friction=MU, link="right_jaw"),
    ]
    return hand.grasp([0.06], contacts)
