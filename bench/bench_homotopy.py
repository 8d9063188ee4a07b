"""Homotopy queries against one get-goal: --alternatives 1 and 10, --in-class.

    python bench/bench_homotopy.py [--goals 9] [--squares 1000]

Maps: jittered squares on a grid (tests/scale_maps.py; 1000 squares make 2,130 cells, many
classes of nearly equal length: the hard case for K shortest classes), maps/cluttered.png
and the MovingAI den501d. One start per map, the same random free goals for every query.
Prints the median and the slowest of each (ms), and how many times one get-goal they cost.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from scale_maps import squares_geojson, write_json  # noqa: E402

import cdt_cli  # noqa: E402


def _timed(fn, goals) -> list[float]:
    out = []
    for g in goals:
        t = time.perf_counter()
        fn(g)
        out.append((time.perf_counter() - t) * 1e3)
    return out


def bench(name: str, m, n_goals: int) -> None:
    rng = np.random.default_rng(7)
    lo, hi = np.array(m.user_bounds[:2]), np.array(m.user_bounds[2:])
    pts = rng.uniform(lo, hi, (50 * n_goals, 2))
    pts = [tuple(p) for p in pts[m.locate(pts) >= 0].tolist()]
    init = m.set_init(pts[0])
    goals = [g for g in pts[1:] if init.get_goal(g).reachable][:n_goals]
    init.alternatives(goals[0], 1)  # the cell graph and its walker, built once per map
    rows = {
        "get-goal": _timed(init.get_goal, goals),
        "get-goal + encoding": _timed(lambda g: init.encoding(init.get_goal(g)), goals),
        "--alternatives 1": _timed(lambda g: init.alternatives(g, 1), goals),
        "--alternatives 10": _timed(lambda g: init.alternatives(g, 10), goals),
    }
    encs = {g: init.encoding(init.get_goal(g)) for g in goals}
    rows["--in-class (the optimum's)"] = _timed(lambda g: init.shortest_in_class(g, encs[g]), goals)
    base = statistics.median(rows["get-goal"])
    print(f"\n{name}: {m.topology.n_cells} cells, {len(goals)} goals")
    print("| query | median ms | slowest ms | x one get-goal (median) |")
    print("|---|---:|---:|---:|")
    for what, ts in rows.items():
        med = statistics.median(ts)
        print(f"| {what} | {med:.3f} | {max(ts):.3f} | {med / base:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--goals", type=int, default=9)
    ap.add_argument("--squares", type=int, default=1000)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sq = write_json(squares_geojson(args.squares), Path(tmp) / "squares.geojson")
        bench(f"{args.squares} squares", cdt_cli.build_map(sq), args.goals)
    bench("cluttered", cdt_cli.build_map(ROOT / "maps" / "cluttered.png"), args.goals)
    den = ROOT / "tests" / "data" / "movingai" / "dao" / "den501d.map"
    bench("den501d", cdt_cli.build_map(den), args.goals)


if __name__ == "__main__":
    main()
