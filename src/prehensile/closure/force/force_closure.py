"""The former single-module path of force closure, kept while callers move.

Everything here lives in :mod:`prehensile.closure.force` (import it from there); this module
only re-exports the public names the old path offered. The settings that were module
constants are fields of :class:`~prehensile.closure.force.NewtonSettings`.
"""

from __future__ import annotations

from .certificates import dual_bound, primal_bound
from .exact import force_closure, force_closure_batch
from .partial import PartialForceClosureResult, partial_force_closure
from .planar import planar_force_closure
from .problem import ForceClosureProblem
from .pyramid import DEFAULT_EDGES, pyramid_edges
from .results import BatchForceClosureResult, ForceClosureResult

__all__ = [
    "DEFAULT_EDGES",
    "BatchForceClosureResult",
    "ForceClosureProblem",
    "ForceClosureResult",
    "PartialForceClosureResult",
    "dual_bound",
    "force_closure",
    "force_closure_batch",
    "partial_force_closure",
    "planar_force_closure",
    "primal_bound",
    "pyramid_edges",
]
