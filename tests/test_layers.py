"""The layers of ARCHITECTURE are the package's folders; each imports only the layers above it.

Checked on the source as text (the AST), so nothing is imported: every intra-package import,
at module level or inside a function, is an edge of the import graph.
"""

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "src" / "prehensile"
#: The layers, top (imports nothing of the package) to bottom. The root's ``errors`` and
#: ``results`` are the foundation every layer may use.
LAYERS = ("numerics", "model", "closure", "quality", "hands", "outputs")
FOUNDATION = {"prehensile.errors", "prehensile.results"}
TOP = {"prehensile", "prehensile.__main__"}
ROBOTICS = {"pinocchio", "coal", "yourdfpy", "trimesh", "lxml", "meshcat", "mujoco"}
#: External packages each layer may not import.
FORBIDDEN = {
    "numerics": ROBOTICS,
    "model": ROBOTICS | {"proxsuite", "numba"},
    "closure": ROBOTICS | {"proxsuite", "numba"},
    "quality": ROBOTICS | {"proxsuite", "numba"},
    "hands": {"meshcat", "proxsuite", "numba"},
    "outputs": {"proxsuite", "numba"},
}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute dotted name a ``from ... import`` names (its package for ``from . import``)."""
    if not node.level:
        return node.module or ""
    is_package = MODULES[module].name == "__init__.py"
    base = module.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def edges(module: str) -> Iterator[tuple[str, list[str]]]:
    """(imported module, names taken from it) for every import of ``module``."""
    tree = ast.parse(MODULES[module].read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, []
        elif isinstance(node, ast.ImportFrom):
            target = resolve(module, node)
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in MODULES:  # ``from package import module``
                    yield sub, []
                else:
                    yield target, [alias.name]


def internal_edges(module: str) -> Iterator[tuple[str, list[str]]]:
    for target, names in edges(module):
        if target.split(".")[0] == "prehensile":
            assert target in MODULES, (module, target)
            yield target, names


def layer(module: str) -> int:
    """Index of the module's layer; -1 for the foundation, len(LAYERS) for the top."""
    if module in FOUNDATION:
        return -1
    if module in TOP:
        return len(LAYERS)
    return LAYERS.index(module.split(".")[1])


def test_every_module_is_in_a_layer():
    for module in MODULES:
        assert module in FOUNDATION | TOP or module.split(".")[1] in LAYERS, module


@pytest.mark.parametrize("module", sorted(MODULES))
def test_a_layer_imports_only_the_layers_above_it(module):
    for target, _ in internal_edges(module):
        assert layer(target) <= layer(module), f"{module} imports {target} (a lower layer)"


@pytest.mark.parametrize("module", sorted(set(MODULES) - FOUNDATION - TOP))
def test_external_packages_by_layer(module):
    external = {t.split(".")[0] for t, _ in edges(module)} - {"prehensile"}
    banned = external & FORBIDDEN[module.split(".")[1]]
    assert not banned, f"{module} imports {sorted(banned)}"


def test_one_module_per_backend():
    users: dict[str, set[str]] = {"proxsuite": set(), "meshcat": set(), "numba": set()}
    for module in MODULES:
        for target, _ in edges(module):
            if target.split(".")[0] in users:
                users[target.split(".")[0]].add(module)
    assert users["proxsuite"] == {"prehensile.numerics.proxqp"}
    assert users["meshcat"] == {"prehensile.outputs.snapshot.recorder"}
    # numba only in the compiled kernels (the numerics modules named *_kernel) and the module
    # that announces their first compilation
    kernels = {m for m in users["numba"] if m.startswith("prehensile.numerics.")}
    compiled = {m for m in kernels if m.endswith("_kernel")}
    assert users["numba"] == compiled | {"prehensile.numerics.compilation"}, users["numba"]
    assert {"prehensile.numerics.newton_kernel", "prehensile.numerics.internal_kernel"} <= kernels


def test_no_import_cycle():
    graph = {m: {t for t, _ in internal_edges(m)} - {m} for m in MODULES}
    # a package's __init__ re-exports its modules: only the root one may, and nothing imports it
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        path.append(m)
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                raise AssertionError("import cycle: " + " -> ".join([*path[path.index(t) :], t]))
            if t not in state:
                visit(t)
        path.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_private_name_crosses_a_module_border(module):
    tree = ast.parse(MODULES[module].read_text())
    imported: set[str] = set()
    for target, names in internal_edges(module):
        for name in names:
            assert not name.startswith("_"), f"{module} imports {name} from {target}"
            imported.add(name)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                if alias.asname:
                    imported.add(alias.asname)
                elif isinstance(node, ast.ImportFrom):
                    imported.add(alias.name)
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in imported
            and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            raise AssertionError(f"{module}:{node.lineno} uses {node.value.id}.{node.attr}")


def test_modules_are_readable_in_one_sitting():
    kernels = {"prehensile.numerics.newton_kernel", "prehensile.numerics.internal_kernel"}
    long = {
        m: n
        for m, p in MODULES.items()
        if m not in kernels and (n := len(p.read_text().splitlines())) > 520
    }
    assert not long, long
