"""Checks of grasp-file fields that raise :class:`~prehensile.SpecError` naming the field.

Every message names the file, the field path (``contacts[2].normal``) and what was expected.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import SpecError


class SpecValidator:
    """Type checks that raise SpecError naming the file and the field path.

    Args:
        source: The grasp file, named in every message (None for data without a file).
    """

    def __init__(self, source: Path | None) -> None:
        self.source = source

    def error(self, path: str, problem: str) -> SpecError:
        """The SpecError for a field path (``contacts[2].normal``) and what is wrong there."""
        where = f"{self.source}: " if self.source is not None else ""
        return SpecError(f"{where}{path + ': ' if path else ''}{problem}")

    def string(
        self, data: Mapping[str, Any], key: str, required: bool = False, path: str | None = None
    ) -> str | None:
        """A required or optional non-empty string field."""
        value = data.get(key)
        if value is None:
            if required:
                raise self.error(path or key, "required field is missing")
            return None
        if not isinstance(value, str) or not value:
            raise self.error(path or key, f"expected a non-empty string, got {describe(value)}")
        return value

    def finite(self, value: Any, path: str) -> float:
        """A finite number (not a boolean)."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, f"expected a number, got {describe(value)}")
        x = float(value)
        if not math.isfinite(x):
            raise self.error(path, f"expected a finite number, got {x}")
        return x

    def positive(self, value: Any, path: str) -> float:
        """A positive finite number."""
        x = self.finite(value, path)
        if x <= 0:
            raise self.error(path, f"expected a positive number, got {x}")
        return x

    def number(
        self,
        data: Mapping[str, Any],
        key: str,
        default: float | None,
        minimum: float | None = None,
        path: str | None = None,
    ) -> Any:
        """An optional finite number field, at least ``minimum``; ``default`` if absent."""
        if data.get(key) is None:
            return default
        x = self.finite(data[key], path or key)
        if minimum is not None and x < minimum:
            raise self.error(path or key, f"must be ≥ {minimum}, got {x}")
        return x

    def choice(
        self,
        data: Mapping[str, Any],
        key: str,
        options: tuple[str, ...],
        default: str | None,
        path: str | None = None,
    ) -> Any:
        """An optional field that must be one of ``options``; ``default`` if absent."""
        value = data.get(key)
        if value is None:
            return default
        if value not in options:
            raise self.error(path or key, f"expected one of {list(options)}, got {value!r}")
        return value

    def vector(
        self, data: Mapping[str, Any], key: str, size: int | None, path: str | None = None
    ) -> tuple[float, ...] | None:
        """An optional list of ``size`` finite numbers (2 or 3 if ``size`` is None)."""
        value = data.get(key)
        where = path or key
        if value is None:
            return None
        if not isinstance(value, list):
            raise self.error(where, f"expected a list of numbers, got {describe(value)}")
        sizes = (size,) if size is not None else (2, 3)
        if len(value) not in sizes:
            want = " or ".join(str(s) for s in sizes)
            raise self.error(where, f"expected {want} numbers, got {len(value)}")
        return tuple(self.finite(x, f"{where}[{i}]") for i, x in enumerate(value))


def describe(value: Any) -> str:
    """A few words naming what a YAML value is, for messages."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"the boolean {value}"
    if isinstance(value, (int, float)):
        return f"the number {value}"
    if isinstance(value, str):
        return f'the string "{value}"'
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, Mapping):
        return "a mapping"
    return type(value).__name__
