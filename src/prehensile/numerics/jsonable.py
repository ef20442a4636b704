"""Conversion of results to JSON-safe values (numbers, strings, lists, dicts, None)."""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """Recursively turn dataclasses, arrays and numpy scalars into JSON-safe values.

    Non-finite floats become ``None`` (JSON has no NaN); enums become their value.
    """
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, enum.Enum):
        return jsonable(value.value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        x = float(value)
        return x if math.isfinite(x) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if hasattr(value, "to_dict") and callable(value.to_dict):
        return jsonable(value.to_dict())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    return str(value)


def result_dict(result: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    """JSON-safe dictionary of a result dataclass: its ``status``, then its fields but ``skip``.

    The ``to_dict`` of the results that export every field (solver diagnostics left out
    through ``skip``); values go through :func:`jsonable`.
    """
    out: dict[str, Any] = {"status": result.status}
    for f in dataclasses.fields(result):
        if f.name not in skip:
            out[f.name] = getattr(result, f.name)
    return dict(jsonable(out))
