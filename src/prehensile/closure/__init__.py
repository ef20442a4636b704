"""The closure layer: what the contacts and the hand can hold (Sections 2 and 3).

* :mod:`.form_closure` — form closure and partial form closure (Propositions 1–4), with
  :mod:`.form_closure_lp` (the margin LP) and :mod:`.certificates` (the checks);
* :mod:`.free_motion_cone` — the free-motion cone, Algorithm 1 (Propositions 5–6), by
  double description or by :mod:`.free_motion_enumeration` (Algorithm 1 as the paper
  states it);
* :mod:`.barrier` — the cone constraints of Eq. (14) as arrays and the barrier of Eq. (15),
  shared by force closure and the quality index;
* :mod:`.force` — exact force closure, Algorithm 2, and its variants (partial, planar,
  pyramids).

Plain matrices in: a :class:`~prehensile.Grasp` or a constraint matrix, no hand needed.
"""
