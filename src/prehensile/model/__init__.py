"""The model layer: the linear model of a grasp (Section 3, Eqs. 1–10).

* :mod:`.contact` — :class:`~prehensile.Contact` and the contact models (Eq. 1, Eq. 11's α);
* :mod:`.grasp_matrix` — the grasp matrix G (Eq. 7) and the constraint matrix GN (Section 2);
* :mod:`.stiffness` — the virtual-spring stiffness K (Cutkosky–Kao);
* :mod:`.internal_forces` — the controllable internal forces F_hc of Eq. (10);
* :mod:`.grasp` — :class:`~prehensile.Grasp`, the model the closure layer analyses;
* :mod:`.grasp_motion` — :class:`~prehensile.GraspMotion`, how contacts and J move with
  parameters (what the gradients consume).

Plain matrices in, no hand needed: Pinocchio, URDF and files are the hands layer's.
"""
