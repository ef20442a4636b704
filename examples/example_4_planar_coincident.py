"""Example 4 of the paper: the limit case h = d − 1 of Algorithm 1 (Fig. 6).

Problem: two contacts at the same point c_1 = c_2 = [-1 0] with n_1 = n_2 = [1 0], and a
third at c_3 = [1 0] with n_3 = [-1 0]. GN = [[1 1 -1], [0 0 0], [0 0 0]] has rank 1, so
h = 2 = d − 1 and W = span{[0 1 0], [0 0 1]}. Since d − h − 1 = 0, the constraints
themselves replace the intersections: w_3 = w_4 = [1 0 0], w_5 = [-1 0 0], all discarded by
the sign test, so CB(U_f) = {±w_1, ±w_2}: A.D. but not S.A.D. Without c_3, w_3 and w_4 pass,
the only vertex of CH{w_3, w_4} is w_3, and CB(U_f) = {±w_1, ±w_2, w_3}: S.A.D.

The converted text of this example needs no correction.
"""

import sys

import numpy as np

import prehensile as ph

POINTS = np.array([[-1, 0], [-1, 0], [1, 0]], float)
NORMALS = np.array([[1, 0], [1, 0], [-1, 0]], float)
PAPER_GN = np.array([[1, 1, -1], [0, 0, 0], [0, 0, 0]], float)

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def spans_y_theta(W: np.ndarray) -> bool:
    """W is an orthonormal basis of span{[0 1 0], [0 0 1]}."""
    return W.shape == (3, 2) and np.allclose(W @ W.T, np.diag([0.0, 1.0, 1.0]), atol=1e-12)


def main() -> int:
    np.set_printoptions(precision=4, suppress=True)
    GN = ph.constraint_matrix(POINTS, NORMALS)
    print("GN:\n", GN)
    expect(np.allclose(GN, PAPER_GN), "GN equals the paper's matrix")

    print("\nthree contacts:")
    cone = ph.free_motion_cone(GN, method="enumeration")  # Algorithm 1 as printed
    print(f"  lineality dimension {cone.h}, {cone.rays.shape[1]} rays")
    expect(spans_y_theta(cone.lineality), "W = span{w_1, w_2} = the (y, θ) plane")
    expect(cone.intersections == 3, "the limit case takes the 3 constraints as candidates")
    expect(cone.rays.shape[1] == 0, "w_3, w_4, w_5 are all discarded")
    expect(cone.convex_basis.shape[1] == 4, "CB(U_f) = {w_1, w_2, −w_1, −w_2}")
    expect(cone.is_accessible and not cone.is_strongly_accessible, "A.D. but not S.A.D.")
    expect(cone.check(), "the cone checks from GN alone")
    part = ph.partial_form_closure(GN, [1.0, 0.0, 0.0])
    expect(part.is_form_closure, "x translations are form-restrained (both sides pinned)")

    print("\nc_3 removed:")
    cone2 = ph.free_motion_cone(GN[:, :2], method="enumeration")
    print("  rays (columns):\n", np.round(cone2.rays, 4))
    expect(spans_y_theta(cone2.lineality), "W is unchanged")
    expect(
        cone2.rays.shape[1] == 1 and np.allclose(cone2.rays[:, 0], [1, 0, 0]),
        "the coincident w_3 and w_4 give one ray, w_3 = [1 0 0]",
    )
    expect(cone2.convex_basis.shape[1] == 5, "CB(U_f) = {w_1, w_2, −w_1, −w_2, w_3}")
    expect(cone2.is_strongly_accessible, "S.A.D.")
    expect(cone2.check(), "the cone checks from GN alone")

    print("\nExample 4 reproduced." if not failures else f"\n{len(failures)} mismatch(es).")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
