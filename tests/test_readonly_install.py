"""cdt runs from an installation it cannot write to, with no HOME: a system install, a
container image, an unprivileged service user. Nothing is compiled or cached at run time, so
every stage works and nothing appears next to the package.

The installed package is a copy of the built one, made read-only (``chmod a-w``). As root the
commands run with the capabilities that bypass file permissions dropped (``setpriv``), so root
is held to the same modes as any other user.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np

import cdt_cli

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(cdt_cli.__file__).resolve().parent


def _freeze(path: Path) -> None:
    """Remove every write bit under ``path``."""
    for p in [path, *path.rglob("*")]:
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))


def _thaw(path: Path) -> None:
    for p in [path, *path.rglob("*")]:
        p.chmod(p.stat().st_mode | stat.S_IWUSR)


def _listing(path: Path) -> list[tuple[str, int]]:
    return sorted((str(p.relative_to(path)), p.stat().st_mtime_ns) for p in path.rglob("*"))


def _run(site: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("HOME", "XDG_CACHE_HOME")}
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # let Python try to write, and fail
    # the installed package's read-only copy first on the path (not the source tree)
    boot = f"import sys; sys.path.insert(0, {str(site)!r}); from cdt_cli.cli import main; main()"
    cmd = [sys.executable, "-c", boot, *args]
    if os.geteuid() == 0:
        drop = "-dac_override,-dac_read_search,-fowner"
        cmd = ["setpriv", f"--bounding-set={drop}", *cmd]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_every_stage_runs_from_a_read_only_install_without_home(tmp_path):
    site = tmp_path / "site"
    shutil.copytree(
        PACKAGE, site / "cdt_cli", ignore=shutil.ignore_patterns("__pycache__", "*.c", "*.pyx")
    )
    work = tmp_path / "work"
    work.mkdir()
    _freeze(site)
    before = _listing(site)
    rng = np.random.default_rng(0)
    goals = rng.uniform(0, 1000, (5000, 2))  # a batch size that once needed a compile cache
    (work / "goals.txt").write_text("".join(f"{x} {y}\n" for x, y in goals))
    try:
        image = str(ROOT / "maps" / "cluttered.png")
        built = _run(site, work, "build-map", image, "-o", "m.cdtmap")
        assert built.returncode == 0, built.stderr
        init = _run(site, work, "set-init", "m.cdtmap", "--start", "500", "500", "-o", "s.cdtinit")
        assert init.returncode == 0, init.stderr
        got = _run(
            site, work, "get-goal", "s.cdtinit", "--goals", "goals.txt", "--format", "csv", "-q"
        )
        assert got.returncode in (0, 3, 4), got.stderr
        assert "Traceback" not in got.stderr
        after = _listing(site)
    finally:
        _thaw(site)
    assert after == before  # nothing written next to the package
    rows = list(csv.DictReader(io.StringIO(got.stdout)))
    assert len(rows) == len(goals)
    # the same answers as this process's own (writable) installation gives
    m = cdt_cli.load_map(work / "m.cdtmap")
    want = m.set_init((500.0, 500.0)).distances(goals)
    lengths = np.array([float(r["length"]) if r["length"] else np.inf for r in rows])
    np.testing.assert_array_equal(lengths, want)  # CSV prints round-trip floats
    assert np.isfinite(want).sum() > len(goals) // 2


def test_no_stage_compiles_at_run_time():
    """Building, SetInit, GetGoal (single and batched), the distance field and export import no
    run-time compiler: every kernel was compiled at install."""
    code = (
        "import sys, numpy as np, cdt_cli\n"
        f"m = cdt_cli.build_map({str(ROOT / 'maps' / 'trap.png')!r}, inflate=2)\n"
        "i = m.set_init(m.snap((100.0, 100.0)))\n"
        "i.get_goal(m.snap((900.0, 900.0)))\n"
        "i.distances(np.random.default_rng(0).uniform(0, 1000, (10000, 2)))\n"
        "i.distance_field()\n"
        "jit = [k for k in ('numba', 'llvmlite', 'pyximport') if k in sys.modules]\n"
        "print(jit)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    assert done.stdout.strip() == "[]", done.stdout + done.stderr
