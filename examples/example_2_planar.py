"""Example 2 of the paper: a planar grasp that is accessible but not strongly (Fig. 4).

Problem: four planar contacts c_1 = [-1 0], c_2 = [-√2/2 -√2/2], c_3 = [0 -1], c_4 = [1 0]
with directions n_1 = [1 0], n_2 = [1 0], n_3 = [0 1], n_4 = [-1 0]. The paper runs
Algorithm 1 and finds CB(U_f) = {w_1, w_2} = {[0 1 0], [0 0 1]}: the object can leave by
motions in the first quadrant of the (y, θ) plane only, so the grasp is A.D. but not S.A.D.
With c_4 removed, CB(U_f) = {w_1, w_2, −w_3}, w_3 = [-1 0 √2], and the grasp is S.A.D.

Corrections to the converted text: the directions are printed as "n_1 = [10]; c_2 = [10];
c_3 = [0 1]; c_4 = [-10]" — the labels c_2, c_3, c_4 stand for n_2, n_3, n_4, and "[10]" is
[1 0] with the space lost (likewise c_1 = "[-10]" is [-1 0]). n_2 = [1 0] is not the normal
of a circle at c_2, but it is the reading the printed GN requires (its second column
(1, 0, √2/2) = (n_2; c_2 × n_2) holds only for n_2 = [1 0]) and the one W_2 and w_3 of the
text are computed with.

Solving strategy: prehensile.free_motion_cone(method="enumeration") runs Algorithm 1
(C(4, 2) = 6 intersections, sign test, extreme rays); form closure and the interior test
come from LPs.
"""

import sys

import numpy as np

import prehensile as ph

S2 = np.sqrt(2) / 2
POINTS = np.array([[-1, 0], [-S2, -S2], [0, -1], [1, 0]], float)
NORMALS = np.array([[1, 0], [1, 0], [0, 1], [-1, 0]], float)
PAPER_GN = np.array([[1, 1, 0, -1], [0, 0, 1, 0], [0, S2, 0, 0]])
W1, W2, W3 = np.array([0, 1, 0.0]), np.array([0, 0, 1.0]), np.array([-1, 0, np.sqrt(2)])

failures: list[str] = []


def expect(ok: bool, what: str) -> None:
    print(f"  [{'ok' if ok else 'MISMATCH'}] {what}")
    if not ok:
        failures.append(what)


def same_rays(R: np.ndarray, expected: list[np.ndarray]) -> bool:
    """The columns of R are the expected vectors up to positive scaling (any order)."""
    if R.shape[1] != len(expected):
        return False
    E = np.array([e / np.linalg.norm(e) for e in expected]).T
    cos = R.T @ E
    return bool(np.all(cos.max(axis=0) > 1 - 1e-9) and np.all(cos.max(axis=1) > 1 - 1e-9))


def report(cone: ph.FreeMotionCone) -> None:
    print(f"  {cone.intersections} intersections, lineality dimension {cone.h}")
    print("  CB(U_f) rays (columns):\n", np.round(cone.rays, 4))
    print(f"  A.D. {cone.is_accessible}, S.A.D. {cone.is_strongly_accessible}")


def main() -> int:
    np.set_printoptions(precision=4, suppress=True)
    GN = ph.constraint_matrix(POINTS, NORMALS)
    print("GN:\n", GN)
    expect(np.allclose(GN, PAPER_GN), "GN equals the paper's matrix")
    expect(np.linalg.matrix_rank(GN) == 3, "GN has full row rank")

    print("\nfour contacts:")
    cone = ph.free_motion_cone(GN, method="enumeration")  # Algorithm 1 as printed
    report(cone)
    expect(cone.intersections == 6, "Algorithm 1 forms the paper's six intersections")
    expect(same_rays(cone.rays, [W1, W2]), "CB(U_f) = {w_1, w_2}")
    expect(cone.is_accessible and not cone.is_strongly_accessible, "A.D. but not S.A.D.")
    expect(cone.check(), "the cone checks from GN alone")
    fc = ph.form_closure(GN)
    u = fc.free_motion
    print(f"  form closure: {fc.is_form_closure}; free motion u = {u}")
    expect(
        u is not None and abs(u[0]) < 1e-9 and min(u[1], u[2]) >= -1e-12,
        "the free motion lies in the first quadrant of the (y, θ) plane",
    )
    part = ph.partial_form_closure(GN, [1.0, 0.0, 0.0])
    print(f"  partial form closure w.r.t. x translations: {part.is_form_closure}")
    expect(part.is_form_closure and part.check(), "x translations are form-restrained")

    print("\nc_4 removed:")
    cone3 = ph.free_motion_cone(GN[:, :3], method="enumeration")
    report(cone3)
    expect(np.all(GN[:, :3].T @ W3 <= 1e-12), "NᵀGᵀw_3 ≤ 0, so w_3 is reversed (as the paper says)")
    expect(same_rays(cone3.rays, [W1, W2, -W3]), "CB(U_f) = {w_1, w_2, −w_3}")
    expect(cone3.is_strongly_accessible, "S.A.D.")
    expect(cone3.check(), "the cone checks from GN alone")

    print("\nExample 2 reproduced." if not failures else f"\n{len(failures)} mismatch(es).")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
