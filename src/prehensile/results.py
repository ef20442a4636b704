"""The protocol every result of prehensile follows.

A result is a frozen dataclass that proves itself: :meth:`Result.check` re-verifies its
certificate from the problem data alone, without trusting the solver that produced it, and
returns a :class:`CertificateCheck` (truthy when the certificate proves the verdict);
:meth:`Result.to_dict` gives a JSON-safe dictionary (numbers, strings, lists, dicts and None;
a non-finite number becomes None).

Every result also has a ``status``, a snake_case string. The spellings shared by all of them:

==================  ===============================================================
``marginal``        the verdict sits on a boundary to within the named tolerance
``undecided``       the computation failed; no verdict is claimed
==================  ===============================================================

and the verdict-specific ones (``form_closure`` / ``not_form_closure``, ``prehensile`` /
``not_prehensile``, ``converged`` / ``not_converged``, ...), listed by each result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

#: The statuses every result spells the same way.
MARGINAL = "marginal"
UNDECIDED = "undecided"


@dataclass(frozen=True)
class CertificateCheck:
    """Outcome of a result's ``check()``: computed from the problem data, not the solver.

    Attributes:
        valid: True when the certificate proves the verdict.
        kind: Which certificate was checked, e.g. ``"null_vector"`` or ``"free_motion"``
            (form closure), ``"interior_force"`` or ``"dual"`` (force closure), ``"both"``
            (a marginal verdict, bounded on both sides) or ``"none"`` (nothing to check).
        message: What was checked, or what failed, in one sentence.
        values: The residuals and bounds the check measured, by name (e.g.
            ``equilibrium_residual``, ``margin_lower``); what each means is said by the
            ``check()`` that fills it.
    """

    valid: bool
    kind: str
    message: str
    values: Mapping[str, float] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return bool(self.valid)

    def __getitem__(self, name: str) -> float:
        """The measured value ``name`` (see ``values``)."""
        return self.values[name]

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary (a non-finite value becomes None)."""
        return {
            "valid": bool(self.valid),
            "kind": self.kind,
            "message": self.message,
            "values": {k: _finite(v) for k, v in self.values.items()},
        }


@runtime_checkable
class Result(Protocol):
    """What every result of prehensile offers (see the module docstring)."""

    @property
    def status(self) -> str:
        """The verdict, a snake_case string (``marginal`` and ``undecided`` shared)."""
        ...

    def check(self) -> CertificateCheck:
        """Re-verify the certificate from the problem data, without the solver."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dictionary of the result."""
        ...


def _finite(value: float) -> float | None:
    x = float(value)
    return x if math.isfinite(x) else None
