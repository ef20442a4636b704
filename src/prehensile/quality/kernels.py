"""The compiled kernels of the grip problems, imported on first use (numba's import is not free).

:func:`kernels` returns :mod:`prehensile.numerics.cone_kernel` (the cones' primitives),
:mod:`prehensile.numerics.rows_kernel` (the problem's rows), :mod:`prehensile.numerics.
barrier_kernel` (the phase one), :mod:`prehensile.numerics.pd_kernel` (the optimal grip)
and :mod:`prehensile.numerics.capacity_kernel` (the capacity); :func:`kernel_params` the
parameter vector of a
:class:`~prehensile.quality.grip_settings.GripSettings`.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .grip_settings import GripSettings


class Kernels(NamedTuple):
    """The compiled modules: cone primitives, rows, the barrier method, the primal-dual one."""

    cone: Any
    rows: Any
    barrier: Any
    pd: Any
    capacity: Any


@lru_cache(maxsize=1)
def kernels() -> Kernels:
    """The five compiled modules, imported (and, on a fresh install, compiled) once."""
    from ..numerics import barrier_kernel, capacity_kernel, cone_kernel, pd_kernel, rows_kernel

    return Kernels(cone_kernel, rows_kernel, barrier_kernel, pd_kernel, capacity_kernel)


def kernel_params(settings: GripSettings) -> NDArray[np.float64]:
    """The kernels' parameter vector of ``settings``, kept on the (frozen) settings object."""
    params = settings.__dict__.get("_kernel_params")
    if params is None:
        params = settings.kernel_params(kernels().barrier.PARAMETERS)
        params.setflags(write=False)
        object.__setattr__(settings, "_kernel_params", params)
    return params
