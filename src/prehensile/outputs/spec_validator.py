"""Checks of grasp-file fields that raise :class:`~prehensile.SpecError` naming the field.

Every message is one line that names the file, the field path (``contacts[2].normal``) and
what was expected, and shows at most a short summary of the offending value
(:func:`describe`), never its whole ``repr``.

Numbers must be finite and of a magnitude the analysis can represent without overflow: the
bounds below are far outside any real grasp (a friction coefficient of a million, a contact a
million kilometres away) and well inside the range of a double, so that squares, products and
inverses formed from them stay finite.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import SpecError

#: Largest magnitude of a length (m), a coordinate, a normal's component, a joint value or an
#: angle: 1e9 (a million km), so that a moment r × f or a square r² of it cannot overflow.
MAX_MAGNITUDE = 1e9
#: Largest Coulomb coefficient μ; the cone's cosine α = 1/√(1 + μ²) stays above 1e-6.
MAX_FRICTION = 1e6
#: Smallest positive friction coefficient μ or μ_t (0 means no friction): 1/μ enters the
#: cone's bounds.
MIN_FRICTION = 1e-12
#: Range of a stiffness (N/m, N·m/rad): every value of ``stiffness`` lies in it ...
STIFFNESS_RANGE = (1e-12, 1e12)
#: ... and the largest given over the smallest given is at most this (the default 1 is within
#: it of any value in the range), so that
#: the composed K = (Ks⁻¹ + J Kq⁻¹ Jᵀ)⁻¹ stays invertible in double precision.
MAX_STIFFNESS_RATIO = 1e12
#: Range of the quality index's forces f_min, f_max and margin κ (N).
FORCE_RANGE = (1e-12, 1e12)
#: Longest problem text in a message, and longest field path (values are summarised first;
#: these only cap what a pathological key or name could add).
MAX_PROBLEM_CHARS = 400
MAX_PATH_CHARS = 160


class SpecValidator:
    """Type checks that raise SpecError naming the file and the field path.

    Args:
        source: The grasp file, named in every message (None for data without a file).
    """

    def __init__(self, source: Path | None) -> None:
        self.source = source

    def error(self, path: str, problem: str) -> SpecError:
        r"""The SpecError for a field path (``contacts[2].normal``) and what is wrong there.

        The message is one printable line: line breaks and other control characters are
        escaped (``\n``), and an overlong path or problem is cut (with "…").
        """
        where = f"{self.source}: " if self.source is not None else ""
        field = f"{shorten(path, MAX_PATH_CHARS)}: " if path else ""
        return SpecError(printable(f"{where}{field}{shorten(problem, MAX_PROBLEM_CHARS)}"))

    def fields(self, data: Mapping[Any, Any], allowed: Iterable[str], path: str = "") -> None:
        """Refuse keys that are not strings or not among ``allowed``, naming the first."""
        known = sorted(allowed)
        for key in data:
            if not isinstance(key, str):
                raise self.error(path, f"{key_problem(path)}, got {describe(key)}")
            if key not in known:
                raise self.error(join_path(path, key), f"unknown field; expected one of {known}")

    def string(
        self, data: Mapping[str, Any], key: str, required: bool = False, path: str | None = None
    ) -> str | None:
        """A required or optional non-empty string field without control characters."""
        value = data.get(key)
        if value is None:
            if required:
                raise self.error(path or key, "required field is missing")
            return None
        if not isinstance(value, str) or not value:
            raise self.error(path or key, f"expected a non-empty string, got {describe(value)}")
        if any(ord(c) < 32 or ord(c) == 127 for c in value):
            raise self.error(path or key, f"{describe(value)} holds a control character")
        return value

    def finite(self, value: Any, path: str, limit: float = MAX_MAGNITUDE) -> float:
        """A finite number (not a boolean) of magnitude at most ``limit``."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, f"expected a number, got {describe(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            raise self.error(path, f"expected a finite number, got {value}")
        if abs(value) > limit:  # exact for ints of any size
            raise self.error(
                path, f"{number(value)} is out of range (at most {limit:g} in magnitude)"
            )
        return float(value)

    def positive(self, value: Any, path: str, bounds: tuple[float, float] | None = None) -> float:
        """A positive finite number, within ``bounds`` (low, high) if given."""
        low, high = bounds if bounds is not None else (0.0, MAX_MAGNITUDE)
        x = self.finite(value, path, high)
        if x <= 0:
            raise self.error(path, f"expected a positive number, got {number(x)}")
        if x < low:
            raise self.error(path, f"{number(x)} is out of range (at least {low:g})")
        return x

    def number(
        self,
        data: Mapping[str, Any],
        key: str,
        default: float | None,
        minimum: float | None = None,
        path: str | None = None,
        limit: float = MAX_MAGNITUDE,
    ) -> Any:
        """An optional finite number field in [minimum, limit]; ``default`` if absent."""
        if data.get(key) is None:
            return default
        x = self.finite(data[key], path or key, limit)
        if minimum is not None and x < minimum:
            raise self.error(path or key, f"must be ≥ {minimum}, got {number(x)}")
        return x

    def coefficient(
        self,
        data: Mapping[str, Any],
        key: str,
        default: float,
        limit: float,
        path: str | None = None,
    ) -> float:
        """An optional friction coefficient: 0 or in [MIN_FRICTION, limit]; ``default`` if unset."""
        x = self.number(data, key, default, minimum=0.0, path=path, limit=limit)
        if 0 < x < MIN_FRICTION:
            raise self.error(
                path or key, f"{number(x)} is out of range (0, or at least {MIN_FRICTION:g})"
            )
        return float(x)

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
        if not isinstance(value, str) or value not in options:
            raise self.error(path or key, f"expected one of {list(options)}, got {describe(value)}")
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

    def number_map(self, value: Any, path: str) -> dict[str, float]:
        """A non-empty mapping of names (strings) to finite numbers (``{joint: value}``)."""
        if not isinstance(value, Mapping) or not value:
            raise self.error(path, f"expected a mapping of names to numbers, got {describe(value)}")
        out = {}
        for key, x in value.items():
            if not isinstance(key, str) or not key:
                raise self.error(path, f"names must be strings, got {describe(key)}")
            out[key] = self.finite(x, join_path(path, key))
        return out


def join_path(path: str, key: str) -> str:
    """The field path of ``key`` inside the mapping at ``path`` (``contacts[0]`` + ``normal``)."""
    return f"{path}.{key}" if path else key


def key_problem(path: str) -> str:
    """What is wrong with a key that is not a string in the mapping at ``path``."""
    return f"{'keys' if path else 'top-level keys (field names)'} must be strings"


def shorten(text: str, limit: int = 60) -> str:
    """``text`` cut to ``limit`` characters, ending in "…" when cut."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


def number(value: int | float) -> str:
    """A number for a message: an integer of many digits by its digit count only."""
    if isinstance(value, int) and abs(value) >= 10**15:
        bits = abs(value).bit_length()
        if bits > 10_000:  # str() of an int refuses past 4300 digits
            return f"an integer of about {int(bits * math.log10(2)) + 1} digits"
        return f"an integer of {len(str(abs(value)))} digits"
    return f"{value:g}" if isinstance(value, float) else str(value)


def describe(value: Any) -> str:
    """A few words naming what a YAML value is, for messages (strings cut to 60 characters)."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return f"the boolean {value}"
    if isinstance(value, (int, float)):
        return f"the number {number(value)}"
    if isinstance(value, str):
        return f'the string "{printable(shorten(value))}"'
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, Mapping):
        return "a mapping"
    return type(value).__name__


def printable(text: str) -> str:
    r"""``text`` with control and other non-printable characters escaped (``\x1b``)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
