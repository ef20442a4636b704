"""Sphinx configuration of prehensile's API reference (built offline, warnings as errors)."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # the checkout's package, installed or not

import prehensile  # noqa: E402

project = "prehensile"
author = "prehensile contributors"
copyright = "prehensile contributors"
release = version = prehensile.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
]
# No intersphinx and no extension that fetches anything: the build runs offline.

html_theme = "furo"
html_title = f"prehensile {release}"
html_static_path: list[str] = []
templates_path: list[str] = []
exclude_patterns = ["_build"]
root_doc = "index"
language = "en"

# Google-style docstrings.
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
# Off: napoleon pastes a stringified annotation into the reST body of an Attributes entry,
# where ``NDArray[numpy.str_]`` reads as a hyperlink reference to "numpy.str" (an error).
# The types are in the signatures and the source; the descriptions give the shapes.
napoleon_attr_annotations = False

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
autodoc_typehints_format = "short"
autodoc_preserve_defaults = True
# Annotations are strings (``from __future__ import annotations``): keep numpy's aliases
# short instead of expanding ArrayLike into its dozen-member union.
autodoc_type_aliases = {"ArrayLike": "ArrayLike", "NDArray": "NDArray"}


def _alias_name(self: object) -> str:
    return str(getattr(self, "name", ""))


try:  # Sphinx 9 evaluates ``ArrayLike | None`` but prints the alias inside it by its repr,
    # "TypeAliasForwardRef('ArrayLike')" (sphinx-doc/sphinx#14004): print its name instead.
    from sphinx.util.inspect import TypeAliasForwardRef
except ImportError:  # older Sphinx leaves such annotations as written, which reads the same
    pass
else:
    TypeAliasForwardRef.__repr__ = _alias_name  # type: ignore[method-assign]
add_module_names = False
python_use_unqualified_type_names = True
toc_object_entries_show_parents = "hide"


def _public_targets(target: str) -> list[str]:
    """``prehensile.<subpackage>....Name[.member]`` -> ``prehensile.Name[.member]``.

    Type hints and docstrings name objects by the module that defines them; the pages
    document them by their stable public path (the modules below the subpackages move).
    Candidates go from the rightmost public name leftwards (``outputs.snapshot`` is a
    subpackage and ``snapshot`` a public function).
    """
    parts = target.split(".")
    if len(parts) > 1 and parts[0] != "prehensile":
        return []
    found = [i for i, part in enumerate(parts) if part in prehensile.__all__]
    return [".".join(["prehensile", *parts[i:]]) for i in reversed(found)]


def _resolve_public(app, env, node, contnode):
    """Resolve references to internal module paths through the public re-exports."""
    if node.get("refdomain") != "py":
        return None
    py = env.get_domain("py")
    for target in _public_targets(node.get("reftarget", "")):
        if target == node.get("reftarget"):
            continue
        for typ in dict.fromkeys((node.get("reftype", "obj"), "obj")):
            ref = py.resolve_xref(env, node["refdoc"], app.builder, typ, target, node, contnode)
            if ref is not None:
                return ref
    return None


_SECTIONS_WITH_LEADING_TYPE = ("Returns:", "Yields:")


def _no_leading_type(app, what, name, obj, options, lines):
    """Keep napoleon from reading "text: more text" as "type: description".

    napoleon takes everything before the first colon of a property's or attribute's first
    line, and of the first line of a Returns or Yields section, as a type
    (sphinx-doc/sphinx#9273), so "Orthonormal basis of the rest of N(G): internal forces not
    controllable." becomes the type "Orthonormal basis of the rest of N(G)". Types here come
    from annotations only, never from docstrings, so an empty type (a leading ": ") is
    given where napoleon would look for one; the text is unchanged.
    """
    if what in ("property", "attribute", "data") and lines and ":" in lines[0]:
        lines[0] = ": " + lines[0]
    for i, line in enumerate(lines[:-1]):
        if line.strip() in _SECTIONS_WITH_LEADING_TYPE:
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            if j < len(lines) and ":" in lines[j]:
                indent = lines[j][: len(lines[j]) - len(lines[j].lstrip())]
                lines[j] = indent + ": " + lines[j].lstrip()


def setup(app):
    """Register the public-path resolver."""
    app.connect("missing-reference", _resolve_public)
    app.connect("autodoc-process-docstring", _no_leading_type, priority=400)  # before napoleon
