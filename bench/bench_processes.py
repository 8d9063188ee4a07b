"""Each stage as a user's shell script runs it: one fresh process per command.

Two measurements, both on the bundled cluttered map:

1. First run against second run on a fresh install. The package is copied (compiled kernels
   included) into an empty directory, and each command runs twice: the first run pays for
   everything a fresh machine pays for, the second is the steady state. Target: first <= 1.2x
   second. Two cases: as ``pip install .`` leaves it (bytecode compiled at install, as pip
   does), and as ``pip install -e .`` leaves it (cdt's own bytecode written by the first run;
   the dependencies' was written when they were installed).
2. Process time next to the import floors, runs interleaved (floor, command, floor, ...) so that
   load on a shared machine hits both alike, bytecode cached as in an installed cdt. Targets:
   ``cdt build-map`` <= 2x ``python -c "import numpy, cv2, msgpack"``; ``cdt set-init`` <= 1.5x
   and a one-goal ``cdt get-goal`` <= 1.3x ``python -c "import numpy, msgpack"``.

    python bench/bench_processes.py [--runs 5] [--map maps/cluttered.png]

Prints medians (and minima, the least disturbed runs) and their ratios.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FLOOR_BUILD = [sys.executable, "-c", "import numpy, cv2, msgpack"]
FLOOR_QUERY = [sys.executable, "-c", "import numpy, msgpack"]


def _seconds(cmd: list[str], env: dict, cwd: Path) -> float:
    t = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    elapsed = time.perf_counter() - t
    if done.returncode not in (0, 3, 4):
        raise SystemExit(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")
    return elapsed


def _commands(image: Path, start, goal) -> dict[str, list[str]]:
    cdt = [sys.executable, "-m", "cdt_cli"]
    return {
        "build-map": [*cdt, "build-map", str(image), "-o", "m.cdtmap", "-q"],
        "set-init": [*cdt, "set-init", "m.cdtmap", "--start", *map(str, start), "-o", "s.cdtinit"],
        "get-goal": [*cdt, "get-goal", "s.cdtinit", "--goal", *map(str, goal)],
    }


def _env(site: Path | None = None, pycache: Path | None = None) -> dict:
    """Bytecode written (this machine may set PYTHONDONTWRITEBYTECODE), into ``pycache`` if
    given; ``site`` first on the path."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    if pycache is not None:
        env["PYTHONPYCACHEPREFIX"] = str(pycache)
    if site is not None:
        env["PYTHONPATH"] = str(site)
    return env


def first_and_second(
    cmds: dict, runs: int, tmp: Path, *, bytecode: bool
) -> dict[str, tuple[list, list]]:
    """Per command: first-run and second-run times over ``runs`` fresh installs (with their
    bytecode compiled at install when ``bytecode``)."""
    import cdt_cli

    package = Path(cdt_cli.__file__).resolve().parent
    out = {name: ([], []) for name in cmds}
    for i in range(runs):
        site = tmp / f"fresh{i}{'b' if bytecode else ''}"
        shutil.copytree(
            package, site / "cdt_cli", ignore=shutil.ignore_patterns("__pycache__", "*.c")
        )
        if bytecode:
            subprocess.run([sys.executable, "-m", "compileall", "-q", str(site)], check=True)
        env = _env(site)
        for name, cmd in cmds.items():  # in stage order: each reads the file the last wrote
            out[name][0].append(_seconds(cmd, env, tmp))
        for name, cmd in cmds.items():
            out[name][1].append(_seconds(cmd, env, tmp))
    return out


def against_floors(cmds: dict, runs: int, tmp: Path) -> dict[str, tuple[list, list]]:
    """Per command: (floor times, command times), interleaved, bytecode warm."""
    env = _env(pycache=tmp / "pycache")
    for cmd in (FLOOR_BUILD, FLOOR_QUERY, *cmds.values()):
        _seconds(cmd, env, tmp)  # warm the file cache and the bytecode
    floors = {"build-map": FLOOR_BUILD, "set-init": FLOOR_QUERY, "get-goal": FLOOR_QUERY}
    out = {name: ([], []) for name in cmds}
    for _ in range(runs):
        for name, cmd in cmds.items():
            out[name][0].append(_seconds(floors[name], env, tmp))
            out[name][1].append(_seconds(cmd, env, tmp))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--map", type=Path, default=REPO / "maps" / "cluttered.png")
    ap.add_argument("--start", type=float, nargs=2, default=(500.0, 500.0))
    ap.add_argument("--goal", type=float, nargs=2, default=(960.0, 960.0))
    a = ap.parse_args()
    cmds = _commands(a.map.resolve(), a.start, a.goal)
    targets = {"build-map": 2.0, "set-init": 1.5, "get-goal": 1.3}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        fresh = {
            "pip install .": first_and_second(cmds, a.runs, tmp, bytecode=True),
            "pip install -e .": first_and_second(cmds, a.runs, tmp, bytecode=False),
        }
        floors = against_floors(cmds, a.runs, tmp)
    med = statistics.median
    for how, times in fresh.items():
        print(f"{how}, {a.runs} fresh installs: first run / second run (target <= 1.2x)")
        for name, (first, second) in times.items():
            print(
                f"  {name:10s} {med(first) * 1e3:7.1f} ms / {med(second) * 1e3:7.1f} ms:"
                f" {med(first) / med(second):.2f}x"
            )
    print(f"process against its import floor, median (min) of {a.runs}, interleaved")
    for name, (floor, cmd) in floors.items():
        print(
            f"  {name:10s} floor {med(floor) * 1e3:6.1f} ({min(floor) * 1e3:6.1f}) ms,"
            f" command {med(cmd) * 1e3:6.1f} ({min(cmd) * 1e3:6.1f}) ms:"
            f" {med(cmd) / med(floor):.2f}x ({min(cmd) / min(floor):.2f}x),"
            f" target <= {targets[name]}x"
        )


if __name__ == "__main__":
    main()
