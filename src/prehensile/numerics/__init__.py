"""Numerics: the ProxQP wrapper, the exact LP solver, compiled kernels, linear algebra, validation.

The layer that knows nothing of grasps.
"""
