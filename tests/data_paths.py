"""Where the tests find their third-party data: ``tests/data`` (credited in its SOURCES.md).

A missing file is an error, never a skip: ``data_file`` and ``data_files`` raise at the point of
use (for module-level constants, when the test module is collected), so a clone without the
data fails instead of passing with the ground-truth tests left out.
"""

from __future__ import annotations

from pathlib import Path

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
