"""The layers of ARCHITECTURE: each module imports only the layers above it."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "src" / "prehensile"
MATH_CORE = {
    "contact", "grasp_matrix", "internal_forces", "grasp", "form_closure",
    "force_closure", "quality", "_barrier", "_newton", "_internal_kernel", "metrics", "_proxqp",
    "errors", "_json",
}  # fmt: skip
HANDS = {"hand", "robots", "objects", "contact_detection"}
ANALYSIS = {"analysis"}
OUTPUTS = {"snapshot", "spec", "cli", "__main__"}
ROBOTICS = {"pinocchio", "coal", "yourdfpy", "trimesh", "lxml", "meshcat"}


def imports(module: str) -> tuple[set[str], set[str]]:
    """(external top-level packages, sibling modules) imported by a module."""
    tree = ast.parse((PACKAGE / f"{module}.py").read_text())
    external, internal = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            external |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if node.module:
                    internal.add(node.module.split(".")[0])
                else:
                    internal |= {a.name for a in node.names}
            elif node.module:
                external.add(node.module.split(".")[0])
    return external, internal


def test_every_module_is_in_a_layer():
    modules = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    assert modules == MATH_CORE | HANDS | ANALYSIS | OUTPUTS


def test_math_core_knows_nothing_of_robots_files_or_outputs():
    for module in MATH_CORE:
        external, internal = imports(module)
        assert not external & ROBOTICS, (module, external & ROBOTICS)
        assert internal <= MATH_CORE, (module, internal - MATH_CORE)


def test_hands_do_not_import_analysis_or_outputs():
    for module in HANDS:
        _, internal = imports(module)
        assert internal <= MATH_CORE | HANDS, (module, internal)


def test_analysis_does_not_import_outputs():
    for module in ANALYSIS:
        _, internal = imports(module)
        assert internal <= MATH_CORE | HANDS | ANALYSIS, (module, internal)


def test_one_module_per_backend():
    users = {m: imports(m)[0] for m in MATH_CORE | HANDS | ANALYSIS | OUTPUTS}
    assert {m for m, ext in users.items() if "proxsuite" in ext} == {"_proxqp"}
    assert {m for m, ext in users.items() if "meshcat" in ext} == {"snapshot"}
    assert {m for m, ext in users.items() if "numba" in ext} == {"_newton", "_internal_kernel"}
