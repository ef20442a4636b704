"""``prehensile compile``: every compiled kernel compiled ahead, in parallel processes.

A fresh install compiles the numba kernels at their first call (a minute or more in all, then
cached by numba beside the modules or under ``NUMBA_CACHE_DIR``). :func:`compile_kernels` does
it once, ahead: it runs two families of small analyses that between them call every kernel
with the argument types real calls use, each family in its own process so that two cores
compile at once. The families share little: the first builds grasps from hands (the grasp
matrix, K and Eq. 10) and decides force closure and the loads; the second works on grasps
given by their matrices (the free-motion cone, the wrench-space hull, the quality index).

Nothing is written but numba's own cache.
"""

from __future__ import annotations

import logging
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..closure.force import force_closure, force_closure_batch, partial_force_closure
from ..closure.force.planar import planar_force_closure
from ..closure.form_closure import form_closure, partial_form_closure
from ..closure.free_motion_cone import free_motion_cone
from ..errors import InvalidInputError
from ..hands.carried import carry_contacts
from ..hands.grasp_derivatives import grasp_motion
from ..hands.loading import load_hand
from ..model.contact import Contact
from ..model.grasp import Grasp
from ..model.grasp_matrix import constraint_matrix
from ..model.stiffness import Stiffness
from ..numerics.compilation import LOGGER
from ..quality.capacity import load_capacity
from ..quality.grasp_stiffness import grasp_stiffness
from ..quality.grip import optimal_grip
from ..quality.index import quality_index, sweep
from ..quality.index_gradient import quality_gradient
from ..quality.loads import Load, gravity_directions
from ..quality.metrics import classic_metrics

__all__ = ["FAMILIES", "FamilyTime", "compile_kernels"]

_MODELS = ("point_with_friction", "soft_finger", "frictionless")


def _torsional(model: str) -> float:
    return 0.01 if model == "soft_finger" else 0.0


def _star_grasp(hand: object, theta_deg: float, model: str, **options: object) -> Grasp:
    """Example 6 at θ: the star gripper's three fingers on the prism's faces."""
    a = 1 / (2 * np.sqrt(3))
    contacts = []
    for i, t in enumerate((90.0, 210.0, 330.0)):
        phi = np.radians(t + theta_deg - 60.0)
        contacts.append(
            Contact(
                link=f"finger_{i + 1}_tip",
                position=[a * np.cos(phi), a * np.sin(phi), 0.0],
                normal=[-np.cos(phi), -np.sin(phi), 0.0],
                friction=1.0,
                model=model,
                torsional_friction=_torsional(model),
            )
        )
    return hand.grasp([0.8 - a], contacts, **options)  # type: ignore[attr-defined]


def _hands_family() -> None:
    """Grasps built from hands, force closure in every form, the grip and the capacity."""
    star = load_hand("star_gripper")
    for model in _MODELS:
        g = _star_grasp(star, 60.0, model, object_origin=[0.0, 0.0, 0.0])
        force_closure(g)
        force_closure_batch([g, _star_grasp(star, 40.0, model)])
        partial_force_closure(g)
    g = _star_grasp(star, 50.0, "point_with_friction", stiffness=Stiffness(normal=2.0, joint=3.0))
    force_closure(g)
    grasp_motion(g)
    for model in _MODELS:  # configurations in bulk, contacts carried with their links
        q = np.array([0.8 - 1 / (2 * np.sqrt(3))])
        carried = carry_contacts(star, q, _star_grasp(star, 60.0, model).contacts)
        force_closure_batch(star.grasp_batch(q + np.array([[0.0], [0.01]]), carried))
    jaw = load_hand("parallel_jaw")
    for model in _MODELS:
        contacts = [
            Contact(link=link, position=[x, 0.0, 0.0], normal=[-np.sign(x), 0.0, 0.0],
                    friction=0.6, model=model, torsional_friction=_torsional(model))
            for link, x in (("left_jaw", -0.03), ("right_jaw", 0.03))
        ]  # fmt: skip
        g = jaw.grasp([0.07], contacts, object_origin=[0.0, 0.0, 0.0])
        load = Load(mass=0.5, center_of_mass=[0.0, 0.0, 0.0], gravity=[0.0, 0.0, -9.81])
        optimal_grip(g, load)
        optimal_grip(g, load, method="pyramid")
        load_capacity(g, load)
        load_capacity(g, Load(mass=0.5, gravity=gravity_directions(8)))
        grasp_stiffness(g)
    planar = load_hand("planar_three_finger")
    contacts = [
        Contact(link=f"finger_{i + 1}_tip", position=p, normal=n, friction=0.3)
        for i, (p, n) in enumerate(
            (([-0.0922, 0.0141], [0.9885, -0.1512]), ([0.0339, -0.0869], [-0.3634, 0.9316]),
             ([0.0583, 0.0728], [-0.6251, -0.7806]))
        )
    ]  # fmt: skip
    g = planar.grasp([0.6, 0.85, 0.6, 0.85, 0.6, 0.85], contacts, object_origin=[0.0, 0.0])
    force_closure(g)
    planar_force_closure(g)


def _random_contacts(rng: np.random.Generator, n: int, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Points on the unit sphere (circle), their normals inward but not through the centre."""
    points = rng.normal(size=(n, dim))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    normals = -points + 0.3 * rng.normal(size=(n, dim))
    return points, normals / np.linalg.norm(normals, axis=1, keepdims=True)


def _matrices_family() -> None:
    """Grasps given by their matrices: the free-motion cone, form closure, hull and index."""
    rng = np.random.default_rng(0)
    for dim, n in ((3, 8), (3, 4), (2, 4)):
        r, nrm = _random_contacts(rng, n, dim)
        A = constraint_matrix(r, nrm)
        free_motion_cone(A).check()
        form_closure(A)
        partial_form_closure(A, np.eye(A.shape[0])[:, :1])
    for dim, models in ((3, _MODELS), (2, ("point_with_friction", "frictionless"))):
        for model in models:
            r, nrm = _random_contacts(rng, 4, dim)
            contacts = [
                Contact(p, v, friction=0.5, model=model, torsional_friction=_torsional(model))
                for p, v in zip(r, nrm, strict=True)
            ]
            g = Grasp.from_matrices(contacts=contacts, object_origin=np.zeros(dim))
            classic_metrics(g)
            quality_index(g)
            sweep([g, g])
    # Example 6's prism held by three contacts (prehensile): the index's compiled gradient
    a = 1 / (2 * np.sqrt(3))
    prism = [
        Contact([a * np.cos(t), a * np.sin(t), 0.0], [-np.cos(t), -np.sin(t), 0.0], friction=1.0)
        for t in np.radians([90.0, 210.0, 330.0])
    ]
    quality_gradient(Grasp.from_matrices(contacts=prism, object_origin=np.zeros(3)))


#: The families :func:`compile_kernels` runs, one process each.
FAMILIES: dict[str, Callable[[], None]] = {
    "grasps from hands, force closure, loads": _hands_family,
    "free-motion cone, form closure, hull, quality index": _matrices_family,
}


@dataclass(frozen=True)
class FamilyTime:
    """One family's wall time (s) in its process."""

    name: str
    seconds: float


def _run(name: str) -> FamilyTime:
    """One family, without the first-compilation notice (compiling is what was asked)."""
    level = LOGGER.level
    LOGGER.setLevel(logging.ERROR)
    try:
        t0 = time.perf_counter()
        FAMILIES[name]()
        return FamilyTime(name, time.perf_counter() - t0)
    finally:
        LOGGER.setLevel(level)


def compile_kernels(jobs: int | None = None) -> list[FamilyTime]:
    """Compile (or load from numba's cache) every kernel, ``jobs`` families at a time.

    Args:
        jobs: Processes to use (default: one per family, at most the CPUs); 1 runs the
            families one after the other in this process.

    Returns:
        Each family's time, in :data:`FAMILIES`' order.

    Raises:
        InvalidInputError: if ``jobs`` is not a positive integer.
    """
    if jobs is None:
        jobs = min(len(FAMILIES), multiprocessing.cpu_count())
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise InvalidInputError(f"jobs must be a positive integer, got {jobs!r}")
    if jobs == 1:
        return [_run(name) for name in FAMILIES]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        return list(pool.map(_run, FAMILIES))
