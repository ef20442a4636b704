"""prehensile: exact closure analysis of robotic grasps (Bicchi, IJRR 1995) on URDF hands.

The public names, with the module that defines each, are listed in ``__init__.pyi`` (the stub
type checkers read). A name's module is imported when the name is first used, so ``import
prehensile`` costs next to nothing and a script pays only for what it calls: numba, Pinocchio
and meshcat are slow to import, and a hand-less analysis needs neither of the last two.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path
from typing import Any

__version__ = "0.1.0"


def _exports() -> tuple[dict[str, str], list[str]]:
    """The stub's map of public name -> defining module (relative), and its ``__all__``."""
    stub = ast.parse(Path(__file__).with_name("__init__.pyi").read_text(encoding="utf-8"))
    where: dict[str, str] = {}
    names: list[str] = []
    for node in stub.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
            where.update((alias.asname or alias.name, "." + node.module) for alias in node.names)
        elif isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            names = list(ast.literal_eval(node.value))
    return where, names


_DEFINED_IN, __all__ = _exports()


def __getattr__(name: str) -> Any:
    module = _DEFINED_IN.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later look-ups do not come here again
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
