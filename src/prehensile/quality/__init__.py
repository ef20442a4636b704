"""The quality layer: how good a grasp is (Section 4).

* :mod:`.index` — the index 1/V̄ of Section 4 and sweeps along a family of grasps (Fig. 9),
  with its settings in :mod:`.index_settings`;
* :mod:`.index_gradient` — the gradient of 1/V̄ w.r.t. the contacts or along a motion (the
  envelope theorem, the derivative of F_hc as a subspace), from :mod:`.index_adjoint`;
* :mod:`.metrics` — the classic kinematics-blind metrics (σ_min(G), isotropy,
  Ferrari–Canny ε), for comparison.
"""
