"""The index structure of a contact layout: which rows of E belong to which contact.

A *layout* is the tuple of contact models and the dimension of the contact points. Every
grasp of a batch shares one, and everything here is a pure function of it (hence memoised):
the rows of E each contact's force components occupy, padded to the largest contact, and
masks of the frictionless contacts, the soft fingers and their force components.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Layout:
    """Index structure of a contact layout (models and dimension), shared by its grasps.

    Attributes:
        rows: (n, k) row of E of component j of contact i (m, one past the last row, pads).
        slices: Force components of each contact in p.
        frictionless: (n,) True for frictionless contacts.
        frictionless_idx: Indices of the frictionless contacts.
        frictional: Indices of the contacts with friction.
        soft: Indices of the soft fingers.
        force_mask: (n, k) True for force components (not torsion, not padding), or None
            when no contact is a soft finger.
        soft_mask: (n,) True for soft fingers.
        kernel: (n, k + 2) the layout as the compiled kernel takes it: ``rows``, then 1 for
            a frictionless contact, then 1 for a soft finger.
    """

    rows: NDArray[np.int64]
    slices: tuple[slice, ...]
    frictionless: NDArray[np.bool_]
    frictionless_idx: NDArray[np.intp]
    frictional: NDArray[np.intp]
    soft: NDArray[np.intp]
    force_mask: NDArray[np.bool_] | None
    soft_mask: NDArray[np.bool_]
    kernel: NDArray[np.int64]


def component_count(model: str, dim: int) -> int:
    """Force components of one contact: 1 frictionless, 4 soft finger, ``dim`` otherwise."""
    return 1 if model == "frictionless" else (4 if model == "soft_finger" else dim)


@lru_cache(maxsize=256)
def layout(models: tuple[str, ...], dim: int) -> Layout:
    """The :class:`Layout` of a contact layout (a pure function of it, hence memoised)."""
    sizes = [component_count(mdl, dim) for mdl in models]
    n, k, m = len(sizes), max(sizes), sum(sizes)
    rows = np.full((n, k), m, dtype=np.int64)
    slices = []
    start = 0
    for i, size in enumerate(sizes):
        rows[i, :size] = np.arange(start, start + size)
        slices.append(slice(start, start + size))
        start += size
    frictionless = np.array([mdl == "frictionless" for mdl in models], dtype=bool)
    soft_mask = np.array([mdl == "soft_finger" for mdl in models], dtype=bool)
    soft = np.flatnonzero(soft_mask)
    force_mask = None
    if soft.size:
        force_mask = np.zeros((n, k), dtype=bool)
        for i, size in enumerate(sizes):
            force_mask[i, : min(size, 3)] = True
        force_mask.setflags(write=False)
    kernel = np.concatenate([rows, frictionless[:, None], soft_mask[:, None]], axis=1)
    kernel = kernel.astype(np.int64)
    for arr in (rows, frictionless, soft, soft_mask, kernel):
        arr.setflags(write=False)
    return Layout(
        rows,
        tuple(slices),
        frictionless,
        np.flatnonzero(frictionless),
        np.flatnonzero(~frictionless),
        soft,
        force_mask,
        soft_mask,
        kernel,
    )
