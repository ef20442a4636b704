"""Shared fixtures."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


@pytest.fixture(scope="module")
def jaw():
    """The parallel jaw's grasp of tests/jaw_grasp.py (the grip and capacity closed forms).

    Modules with a ``jaw`` of their own (another grasp, or a hand) override it.
    """
    from jaw_grasp import parallel_jaw_grasp

    return parallel_jaw_grasp()
