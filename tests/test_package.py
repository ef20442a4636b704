"""The package root: its public names, each imported from its module when first used."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import prehensile as ph

STUB = Path(ph.__file__).with_name("__init__.pyi")
#: Packages a bare ``import prehensile`` must not import (each costs 0.1-0.6 s).
HEAVY = ("numpy", "scipy", "numba", "pinocchio", "coal", "yourdfpy", "trimesh", "meshcat", "yaml")


def _stub_imports() -> dict[str, str]:
    """name -> module, read from the stub with the AST here (not with the package's reader)."""
    names = {}
    for node in ast.parse(STUB.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ImportFrom):
            assert node.level == 1, ast.unparse(node)
            for alias in node.names:
                assert alias.asname is None, ast.unparse(node)
                names[alias.name] = f"prehensile.{node.module}"
    return names


def test_import_prehensile_imports_nothing_heavy():
    code = "import sys, prehensile; print(sorted(m.split('.')[0] for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(ast.literal_eval(out.stdout))
    assert loaded.isdisjoint(HEAVY), loaded & set(HEAVY)


def test_every_public_name_is_the_object_its_module_defines():
    imports = _stub_imports()
    assert sorted(imports) == sorted(n for n in ph.__all__ if n != "__version__")
    assert len(set(ph.__all__)) == len(ph.__all__)
    for name, module in imports.items():
        defined = sys.modules.get(module) or __import__(module, fromlist=[name])
        assert getattr(ph, name) is getattr(defined, name), name
    assert set(ph.__all__) <= set(dir(ph))


def test_star_import_and_unknown_names():
    namespace: dict[str, object] = {}
    exec("from prehensile import *", namespace)
    assert {n for n in namespace if not n.startswith("__")} == set(ph.__all__) - {"__version__"}
    try:
        ph.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:
        raise AssertionError("an unknown name must raise AttributeError")
