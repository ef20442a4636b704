"""The API reference builds with warnings as errors, and its pages say what they promise.

The build runs once per session, exactly as documented
(``python -m sphinx -W --keep-going -b html docs OUT``); the pages are then read back as HTML,
independently of Sphinx, to check the index of the paper's equations and the links from the
equation page to the reference pages.
"""

import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import urljoin, urlsplit

import pytest

import prehensile as ph

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"

pytest.importorskip("sphinx", reason="the docs tools come with the test extra")
pytest.importorskip("furo", reason="the docs tools come with the test extra")

#: The paper's items the equation page must map, as the index names them.
PAPER_ITEMS = [
    *(f"Eq. ({k})" for k in (1, 5, 7, 10, 11, 13, 14)),
    *(f"Proposition {k}" for k in range(1, 8)),
    *(f"Definition {k}" for k in (1, 3, 6)),
    "Corollary 1",
    "Algorithm 1",
    "Algorithm 2",
    "Section 4 index",
    *(f"Example {k}" for k in range(1, 7)),
    "Fig. 7",
    "Fig. 9",
]


class Page(HTMLParser):
    """The element ids of one HTML page and its links, each with the text it shows."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[tuple[str, str]] = []
        self._open: list[list[str]] = []  # (href, text parts) of the <a> elements open

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if attrs.get("id"):
            self.ids.add(attrs["id"])
        if tag == "a":
            self._open.append([attrs.get("href") or ""])

    def handle_data(self, data):
        for link in self._open:
            link.append(data)

    def handle_endtag(self, tag):
        if tag == "a" and self._open:
            href, *text = self._open.pop()
            self.links.append((href, " ".join("".join(text).split())))


def read(path: Path) -> Page:
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.fixture(scope="module")
def html(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("docs_html")
    r = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", str(DOCS), str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, f"sphinx-build failed:\n{r.stderr[-6000:]}"
    return out


def target(page: Path, href: str, root: Path) -> tuple[Path, str]:
    """The file and fragment an href of ``page`` points to."""
    url = urlsplit(urljoin(page.relative_to(root).as_posix(), href))
    return root / url.path, url.fragment


def test_the_build_passes_with_warnings_as_errors(html):
    for name in ("index", "quickstart", "conventions", "equations", "genindex"):
        assert (html / f"{name}.html").is_file(), name
    for layer in ("numerics", "model", "closure", "quality", "hands", "outputs"):
        assert (html / "api" / f"{layer}.html").is_file(), layer


def test_genindex_leads_to_every_equation_of_the_paper(html):
    links = read(html / "genindex.html").links
    for item in PAPER_ITEMS:
        hrefs = [href for href, text in links if text == item]
        assert hrefs, f"{item!r} is not an entry of the general index"
        assert any(
            target(html / "genindex.html", h, html)[0] == html / "equations.html" for h in hrefs
        ), f"the index entry {item!r} does not lead to the equation page: {hrefs}"


def test_equation_page_links_to_the_reference_of_force_closure(html):
    documented = {
        path: read(path).ids for path in html.rglob("*.html") if path.name != "genindex.html"
    }
    home = [path for path, ids in documented.items() if "prehensile.force_closure" in ids]
    assert home, "no page documents prehensile.force_closure"
    equations = html / "equations.html"
    targets = {target(equations, href, html) for href, _ in read(equations).links}
    assert (home[0], "prehensile.force_closure") in targets
    # and a name of each layer the page maps the paper onto
    for name in ("free_motion_cone", "controllable_internal_forces", "quality_index", "sweep"):
        assert any(fragment == f"prehensile.{name}" for _, fragment in targets), name


def test_every_public_name_is_documented(html):
    ids = set().union(*(read(path).ids for path in (html / "api").glob("*.html")))
    missing = [n for n in ph.__all__ if n != "__version__" and f"prehensile.{n}" not in ids]
    assert not missing, f"public names without a reference entry in docs/api/: {missing}"
