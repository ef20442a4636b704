"""Example 3 of the paper: three planar contacts whose normals meet at one point (Fig. 5).

Problem: c_1 = [-1 0], c_2 = [-1/2 -√3/2], c_3 = [1/2 -√3/2] on the unit circle with
directions n_1 = [1 0], n_2 = [1/2 √3/2], n_3 = [-1/2 √3/2], all through the centre. GN has a
zero moment row, so rank GN = 2 and W = N(GNᵀ) = span [0 0 1] (rotation about the centre is
free both ways, Proposition 3). Algorithm 1 in its rank-deficient form intersects the
constraint nullspaces d − h − 1 = 1 at a time; w_3 = [√3 -1 0] fails both sign tests, and
CB(U_f) = {w_1, −w_1, w_2, w_4} with w_1 = [0 0 1], w_2 = [0 1 0], w_4 = [√3 1 0]: S.A.D.

The converted text of this example needs no correction.
"""

import sys

import numpy as np

import prehensile as ph

S3 = np.sqrt(3)
POINTS = np.array([[-1, 0], [-0.5, -S3 / 2], [0.5, -S3 / 2]])
NORMALS = np.array([[1, 0], [0.5, S3 / 2], [-0.5, S3 / 2]])
PAPER_GN = np.array([[1, 0.5, -0.5], [0, S3 / 2, S3 / 2], [0, 0, 0]])
W1, W2, W3, W4 = (np.array(v, float) for v in ([0, 0, 1], [0, 1, 0], [S3, -1, 0], [S3, 1, 0]))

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


def main() -> int:
    np.set_printoptions(precision=4, suppress=True)
    GN = ph.constraint_matrix(POINTS, NORMALS)
    print("GN:\n", GN)
    expect(np.allclose(GN, PAPER_GN), "GN equals the paper's matrix")

    cone = ph.free_motion_cone(GN, method="enumeration")  # Algorithm 1 as printed
    print("lineality W (columns):\n", np.round(cone.lineality, 4))
    print("rays (columns):\n", np.round(cone.rays, 4))
    print(f"CB(U_f) has {cone.convex_basis.shape[1]} vectors; {cone.intersections} intersections")
    expect(cone.h == 1 and abs(abs(cone.lineality[2, 0]) - 1) < 1e-12, "W = span [0 0 1]")
    expect(cone.intersections == 3, "intersections taken d − h − 1 = 1 at a time")
    S = GN.T @ W3
    expect(S.min() < 0 < S.max(), "w_3 fails both sign tests and is discarded")
    expect(same_rays(cone.rays, [W2, W4]), "the rays are w_2 and w_4")
    expect(cone.convex_basis.shape[1] == 4, "CB(U_f) = {w_1, −w_1, w_2, w_4}")
    expect(cone.is_strongly_accessible, "S.A.D. (Proposition 6)")
    expect(cone.check(), "the cone checks from GN alone")

    fc = ph.form_closure(GN)
    print(f"\nform closure: {fc.reason}")
    expect(not fc.is_form_closure and fc.check(), "not form closure, free motion certified")
    rot = ph.partial_form_closure(GN, [0.0, 0.0, 1.0])
    expect(not rot.is_form_closure, "rotations about the centre are not restrained")

    print("\nExample 3 reproduced." if not failures else f"\n{len(failures)} mismatch(es).")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
