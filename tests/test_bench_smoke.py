"""bench/compare.py --quick on one small map writes every table of the comparison.

The peers it runs (the ``bench`` extra) pin other versions of cdt's own dependencies
(extremitypathfinder: numpy<2), so they live in an environment of their own: the test runs
compare.py with ``$CDT_BENCH_PYTHON`` (CI sets it to its bench venv), else with this
interpreter when the peers are installed here. Without either it is skipped and says why; in
CI (``CI`` set) it fails instead, so CI never passes without it.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

PEERS = ("ompl", "extremitypathfinder", "skfmm", "matplotlib", "numba", "psutil")
ROOT = Path(__file__).resolve().parents[1]
HEADINGS = (
    "### cdt",
    "### Homotopy-relevant events",
    "### OMPL",
    "### extremitypathfinder and scikit-fmm",
    "### Per map",
)


def table_rows(text: str, heading: str) -> list[str]:
    """Data rows of the first markdown table after ``heading``."""
    lines = text.split(heading + "\n", 1)[1].splitlines()
    first = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    rows = []
    for ln in lines[first + 2 :]:
        if not ln.startswith("|"):
            break
        rows.append(ln)
    return rows


def bench_python() -> str:
    """The interpreter with the bench peers installed."""
    given = os.environ.get("CDT_BENCH_PYTHON")
    if given:
        return given
    missing = [m for m in PEERS if importlib.util.find_spec(m) is None]
    if missing:
        why = (
            f"the bench extra is not installed here (no {', '.join(missing)}): install "
            "'.[bench]' in a venv of its own and set CDT_BENCH_PYTHON to its python"
        )
        if os.environ.get("CI"):
            pytest.fail(why)
        pytest.skip(why)
    return sys.executable


@pytest.mark.timeout(600)  # the peers compile their numba code on first use
def test_quick_one_map(tmp_path: Path) -> None:
    out = tmp_path / "bench.md"
    out.write_text(
        "# Benchmarks\n\nkept text\n\n<!-- compare:begin -->\nold\n<!-- compare:end -->\n"
    )
    run = subprocess.run(
        [
            bench_python(),
            str(ROOT / "bench" / "compare.py"),
            "--quick",
            "--maps",
            "trap",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=540,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    text = out.read_text()
    assert "kept text" in text and "\nold\n" not in text
    assert text.count("<!-- compare:begin -->") == 1
    for h in HEADINGS:
        assert h in text, h
    assert "python bench/compare.py --quick --maps trap" in text
    cdt_rows = table_rows(text, "### cdt")
    assert len(cdt_rows) == 1 and cdt_rows[0].startswith("| trap |")
    planners = {r.split("|")[2].strip() for r in table_rows(text, "### OMPL")}
    assert planners == {"RRT*", "PRM*", "Informed-RRT*", "BIT*"}
    peer = table_rows(text, "### extremitypathfinder and scikit-fmm")[0].split("|")
    fmm_error = float(peer[-2].split()[0])
    assert 0 <= fmm_error < 0.05  # FMM is first-order accurate: a few per cent at most
    assert (tmp_path / "images" / "bench_times.png").stat().st_size > 0
    assert (tmp_path / "images" / "bench_ompl.png").stat().st_size > 0
