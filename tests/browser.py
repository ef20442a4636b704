"""Headless Chromium for the snapshot tests: find it, and screenshot a page with it.

Without Chromium the browser tests skip, unless ``PREHENSILE_REQUIRE_BROWSER=1`` (CI), where
they fail.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

#: How long Chromium may run the page before its screenshot (virtual ms).
BUDGET_MS = 5000
#: Seconds after which a hung browser is killed and the test fails.
BROWSER_TIMEOUT = 180


def chromium() -> str:
    """The Chromium executable (the test skips, or fails in CI, without one)."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    if os.environ.get("PREHENSILE_REQUIRE_BROWSER") == "1":
        pytest.fail("PREHENSILE_REQUIRE_BROWSER=1 but no chromium is installed")
    pytest.skip("chromium is not installed")


def screenshot(exe: str, page: Path, size: tuple[int, int], profile: Path) -> np.ndarray:
    """Chromium's screenshot (height x width x 3, int16) of a page at a window size."""
    png = page.with_suffix(".png")
    cmd = [
        exe,
        "--headless",
        "--no-sandbox",  # required as root
        "--enable-unsafe-swiftshader",  # software WebGL; without it the canvas stays blank
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--no-first-run",
        "--disable-sync",
        f"--user-data-dir={profile}",
        f"--window-size={size[0]},{size[1]}",
        f"--virtual-time-budget={BUDGET_MS}",  # let the page's fetches and first frames run
        f"--screenshot={png}",
        page.as_uri(),
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        _, err = proc.communicate(timeout=BROWSER_TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the browser and the helpers it started
        proc.communicate()
        pytest.fail(f"chromium took more than {BROWSER_TIMEOUT} s on {page}")
    assert png.is_file(), f"chromium wrote no screenshot:\n{err[-2000:]}"
    return np.asarray(Image.open(png).convert("RGB"), dtype=np.int16)


def screenshot_grid(
    exe: str,
    pages: Mapping[str, str | Path],
    folder: Path,
    size: tuple[int, int],
    columns: int,
) -> dict[str, np.ndarray]:
    """Screenshots of several pages in ONE browser run: tiles of a grid, by page name.

    Each page (its HTML, written to ``folder/<name>.html``, or a file already in ``folder``)
    is shown in an iframe of the window's ``size`` (width, height), ``columns`` a row, in
    the order given; one Chromium start-up instead of one per page.
    """
    width, height = size
    paths = {}
    for name, page in pages.items():
        if isinstance(page, str):
            path = folder / f"{name}.html"
            path.write_text(page)
            page = path
        paths[name] = page
    tiles = {name: divmod(k, columns) for k, name in enumerate(paths)}  # (row, column)
    frames = "".join(
        f'<iframe src="{p.name}" style="left:{c * width}px;top:{r * height}px"></iframe>'
        for p, (r, c) in zip(paths.values(), tiles.values())
    )
    grid = folder / "grid.html"
    grid.write_text(
        '<!DOCTYPE html><html><head><meta charset="utf-8"><style>body{margin:0;overflow:hidden}'
        f"iframe{{position:absolute;width:{width}px;height:{height}px;border:0}}</style>"
        f"</head><body>{frames}</body></html>"
    )
    rows = -(-len(paths) // columns)
    image = screenshot(exe, grid, (columns * width, rows * height), folder / "profile")
    assert image.shape == (rows * height, columns * width, 3)
    return {
        name: image[r * height : (r + 1) * height, c * width : (c + 1) * width]
        for name, (r, c) in tiles.items()
    }
