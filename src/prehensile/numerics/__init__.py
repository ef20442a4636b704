"""The numerics layer: solvers and linear algebra that know nothing of grasps.

* :mod:`.proxqp` — the ProxSuite wrapper (the only module importing ``proxsuite``), with its
  problem form :mod:`.qp_problem` and :mod:`.solver_settings`;
* :mod:`.lp` — the LP result types both solvers return; :mod:`.simplex` — the exact basis
  solve of small standard-form LPs;
* :mod:`.linalg` — ranks, ranges, null spaces, sign conventions and their tolerances;
* :mod:`.validation` — input checks shared by the layers below;
* :mod:`.internal_kernel`, :mod:`.newton_kernel` — the compiled (numba) kernels of Eq. (10)
  and of Algorithm 2's Newton iteration; :mod:`.grasp_kernel` — J, G, K and E of a contact
  set from a hand's joint twists in one call (and of a batch of configurations);
  :mod:`.index_kernel` — that of the Section 4 index;
  :mod:`.motion_kernel` — the free-motion cone by double description; :mod:`.hull_kernel` —
  a convex hull's distance to a point and volume (the Ferrari–Canny wrench space); both on
  :mod:`.dense_kernel` (small dense linear algebra: Jacobi SVD, Householder normals);
* :mod:`.jsonable` — results to JSON-safe values.
"""
