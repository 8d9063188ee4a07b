"""Start-up cost of one query: a one-goal ``cdt get-goal`` process against the import floor.

The floor is ``python -c "import numpy, msgpack"`` (what reading a .cdtinit needs at least).
Runs are interleaved (floor, query, floor, query, ...) so that load on a shared machine hits
both alike; prints the medians and their ratio, and the minima (the least disturbed runs);
target <= 1.3x (docs/benchmarks.md). Bytecode is cached (in a temporary PYTHONPYCACHEPREFIX,
even when PYTHONDONTWRITEBYTECODE is set), as in an installed cdt: numpy and msgpack are never
recompiled either.

    python bench/bench_cli_import.py [--runs 5] [--map maps/maze.png]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _seconds(cmd: list[str], env: dict) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=False, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--map", type=Path, default=REPO / "maps" / "maze.png")
    a = ap.parse_args()
    import cdt_cli

    with tempfile.TemporaryDirectory() as tmp:
        m = cdt_cli.build_map(a.map)
        m.save(Path(tmp) / "q.cdtmap")
        path = Path(tmp) / "q.cdtinit"
        m.set_init(_free(m)).save(path)
        goal = _free(m, other=True)
        floor = [sys.executable, "-c", "import numpy, msgpack"]
        query = [sys.executable, "-m", "cdt_cli", "get-goal", str(path), "--goal", *map(str, goal)]
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        _seconds(query, env)  # warm the file cache, write the bytecode
        floors, queries = [], []
        for _ in range(a.runs):
            floors.append(_seconds(floor, env))
            queries.append(_seconds(query, env))
    f, q = statistics.median(floors), statistics.median(queries)
    fm, qm = min(floors), min(queries)
    print(
        f"median: import floor {f * 1e3:.1f} ms, one-goal get-goal {q * 1e3:.1f} ms: {q / f:.2f}x"
        f"; min: {fm * 1e3:.1f} ms, {qm * 1e3:.1f} ms: {qm / fm:.2f}x"
    )


def _free(m, other: bool = False) -> tuple[float, float]:
    """A free point of the map: the centre of its first (or last) convex cell."""
    i = m.topology.n_cells - 1 if other else 0
    centre = m.topology.cell_polygon(i).mean(axis=0)
    x, y = m.frame.to_frame(centre[None, :])[0]
    return float(x), float(y)


if __name__ == "__main__":
    main()
