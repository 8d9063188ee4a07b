"""Where the tests find their third-party data: ``tests/data`` (credited in its SOURCES.md).

A missing file is an error, never a skip: ``data_file`` and ``data_files`` raise at the point of
use (for module-level constants, when the test module is collected), so a clone without the
data fails instead of passing with the ground-truth tests left out.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
#: Third-party maps, scenarios and reference lengths the tests read.
DATA = TESTS / "data"
#: The maps bundled with cdt itself (credited in maps/SOURCES.md).
MAPS = REPO / "maps"


def data_file(relative: str) -> Path:
    """``tests/data/<relative>``, which must exist."""
    path = DATA / relative
    if not path.is_file():
        raise FileNotFoundError(f"test data {path} is missing (see tests/data/SOURCES.md)")
    return path


def data_files(pattern: str) -> list[Path]:
    """Every file under ``tests/data`` matching ``pattern`` (recursive glob), at least one."""
    paths = sorted(p for p in DATA.rglob(pattern) if p.is_file())
    if not paths:
        raise FileNotFoundError(f"no test data matches {DATA / '**' / pattern}")
    return paths


#: Largest raster the per-pixel property tests check whole (museum.png has 94 M pixels; the
#: promises they check hold for every mask, so a larger map is max-pooled down to this).
PROPERTY_PIXELS = 1 << 21


def pooled(blocked: np.ndarray, max_pixels: int = PROPERTY_PIXELS) -> np.ndarray:
    """``blocked`` itself when it has at most ``max_pixels`` pixels, else max-pooled by the
    smallest integer factor that brings it under (a coarse pixel is blocked when any pixel
    under it is): the map's layout at a coarser grid, walls kept."""
    h, w = blocked.shape
    k = 1
    while (h // k) * (w // k) > max_pixels:
        k += 1
    if k == 1:
        return blocked
    return blocked[: h // k * k, : w // k * k].reshape(h // k, k, w // k, k).any(axis=(1, 3))
