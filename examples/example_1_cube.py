"""Example 1 of the paper: a cube held by seven frictionless contacts is form closure.

Problem (Section 2, Fig. 3): seven point contacts on a unit cube; the paper prints the
constraint matrix GN and the positive null vector x = [1 1 1 1 1 1 2] that proves form
closure by Proposition 2 (GN full row rank, GN x = 0 with x > 0).

Corrections to the converted text, and where the contacts come from:

* the printed x has six entries ("[1 1 1 1 1 2]"); GN has seven columns, and
  GN [1 1 1 1 1 1 2]ᵀ = 0 exactly, so one "1" was lost in the conversion;
* column i of GN is (n_i; c_i × n_i), which fixes c_i up to a slide along n_i. Putting each
  point on the face of the unit cube [0, 1]³ whose inward normal is n_i gives the contacts
  below, which reproduce the printed GN exactly. Six of them sit on cube vertices (three at
  (1, 0, 1), two at (0, 1, 0), one at (1, 1, 1)) and one at the midpoint (0, 1, ½) of an
  edge: the matrix idealises contacts drawn near the corners. No unit cube with contacts in
  the face interiors gives these columns (the contact lines x = 1, y = 0 and x = 0, y = 1
  would need both x = 0 and x = 1 strictly inside a face: a side longer than 1). The same
  contacts moved 0.1 into their faces are still form closure, checked below.

Solving strategy: prehensile.form_closure solves one always-feasible LP with ProxQP
(max t: x = Z y ≥ t, Σx ≤ 1 over a basis Z of N(GN)); the certificate x is then checked
from GN alone.
"""

import sys

import numpy as np

import prehensile as ph

PAPER_GN = np.array(
    [
        [0, 0, -1, 0, 0, -1, 1],
        [0, 1, 0, 0, -1, 0, 0],
        [-1, 0, 0, 1, 0, 0, 0],
        [0, -1, 0, 1, 0, 0, 0],
        [1, 0, -1, 0, 0, -1, 0.5],
        [0, 1, 0, 0, 0, 1, -1],
    ]
)
PAPER_X = np.array([1, 1, 1, 1, 1, 1, 2.0])  # corrected: seven entries

POINTS = np.array(
    [[1, 0, 1], [1, 0, 1], [1, 0, 1], [0, 1, 0], [0, 1, 0], [1, 1, 1], [0, 1, 0.5]], float
)
NORMALS = np.array(
    [[0, 0, -1], [0, 1, 0], [-1, 0, 0], [0, 0, 1], [0, -1, 0], [-1, 0, 0], [1, 0, 0]], float
)

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def main() -> int:
    np.set_printoptions(precision=4, suppress=True)
    GN = ph.constraint_matrix(POINTS, NORMALS)
    print("GN from the reconstructed contacts:\n", GN)
    expect(np.array_equal(GN, PAPER_GN), "GN equals the paper's matrix entry for entry")
    expect(np.allclose(GN @ PAPER_X, 0), "GN x = 0 for the paper's (corrected) x")

    res = ph.form_closure(GN)
    x = res.certificate
    print(f"\nverdict: {res.reason}")
    print("certificate x (Σx = 1):", x, " scaled to x_1 = 1:", x / x[0])
    print(f"‖GN x‖ = {np.linalg.norm(GN @ x):.2e},  min x = {x.min():.4f},  rank {res.rank}")
    if res.lp is not None:
        print(
            f"ProxQP: {res.lp.iterations} iterations, primal residual "
            f"{res.lp.primal_residual:.1e}, dual {res.lp.dual_residual:.1e}, "
            f"gap {res.lp.duality_gap:.1e}"
        )
    expect(res.is_form_closure, "the cube is form closure (paper: Proposition 2)")
    expect(res.rank == 6, "GN has full row rank 6")
    expect(np.allclose(x / x[0], PAPER_X, atol=1e-9), "x is the paper's x up to scale")
    expect(res.check(), "the certificate checks from GN alone")

    cone = ph.free_motion_cone(GN)
    expect(not cone.is_accessible, "no free motion: U_f = {0}, not accessible (Definition 3)")

    inset_points = POINTS.copy()
    for i, n in enumerate(NORMALS):
        for axis in np.flatnonzero(n == 0):
            inset_points[i, axis] += 0.1 if POINTS[i, axis] < 0.5 else -0.1
    inset = ph.form_closure(ph.constraint_matrix(inset_points, NORMALS))
    print(f"\ncontacts moved 0.1 into their faces: margin {inset.margin:.3f}")
    expect(inset.is_form_closure and inset.check(), "still form closure inside the faces")

    contacts = [ph.Contact(p, n, model="frictionless") for p, n in zip(POINTS, NORMALS)]
    via_grasp = ph.form_closure(ph.Grasp.from_matrices(contacts))
    expect(via_grasp.is_form_closure, "the same verdict through a Grasp of the contacts")

    print("\nExample 1 reproduced." if not failures else f"\n{len(failures)} mismatch(es).")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
