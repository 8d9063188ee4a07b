"""Time one GetGoal in-process on the paper maps: the public call against the compiled kernel.

Usage: python bench/bench_get_goal.py [--goals N] [--reps R] [--passes P] [--maps NAME ...]

For each of the bundled paper maps (maps/tasks.json, start as there) and the authors' maps
(tests/data/authors, the start of bench/bench_cdt.py's tasks), built with the defaults and not
timed, on ``--goals`` random free goals (seed 1):

- ``Init.get_goal(goal)``: the public call, a ``GoalResult`` with its path;
- ``GoalEvaluator.answer_one(x, y)``: the compiled closed form alone (point location and the
  best candidate, local frame, no path), as a Python call;
- ``Init.get_goals(goals)``, ``Init.paths(goals)`` and ``Init.get_goals_arrays(goals)``: the
  batch calls (results, arrays with paths, lengths only), per goal.

Single calls are timed per goal, ``--reps`` calls of the same goal at a time (the timer's
resolution is not far below one call), and the median is over goals; each figure is the median
of ``--passes`` interleaved passes (the machines are shared and noisy: compare medians, and the
public call against the kernel of the same run). Prints a markdown table, microseconds.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import cdt_cli

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
from bench_cdt import AUTHORS  # noqa: E402  (the authors' tasks, one table for every bench)


def paper_maps() -> list[tuple[str, Path, tuple[float, float]]]:
    """(name, image, start) of the bundled paper maps, then of the authors' maps."""
    tasks = json.loads((ROOT / "maps" / "tasks.json").read_text())
    found = [(n, ROOT / "maps" / t["image"], tuple(t["start"])) for n, t in tasks.items()]
    for rel, (start, _) in AUTHORS.items():
        path = ROOT / "tests" / "data" / "authors" / rel
        if path.is_file():
            found.append((f"authors {rel.removesuffix('.png')}", path, start))
    return found


def free_goals(m: cdt_cli.Map, n: int, seed: int = 1) -> np.ndarray:
    """``n`` uniformly random points of the free space (map frame)."""
    lo, hi = np.asarray(m.user_bounds).reshape(2, 2)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(lo, hi, (n * 20, 2))
    return pts[m.locate(pts) >= 0][:n]


def per_call(fn, args: list[tuple], reps: int) -> float:
    """Median over ``args`` of the seconds one ``fn(*a)`` takes (``reps`` calls timed)."""
    ts = []
    clock = time.perf_counter
    for a in args:
        t = clock()
        for _ in range(reps):
            fn(*a)
        ts.append((clock() - t) / reps)
    return statistics.median(ts)


def batch(fn, goals: np.ndarray) -> float:
    """Seconds a goal of one call on every goal."""
    t = time.perf_counter()
    fn(goals)
    return (time.perf_counter() - t) / len(goals)


def bench_map(path: Path, start, n: int, reps: int, passes: int) -> dict[str, float]:
    m = cdt_cli.build_map(path)
    init = m.set_init(m.snap(start))
    goals = free_goals(m, n)
    user = [(float(x), float(y)) for x, y in goals]
    local = [m.point_to_local(x, y) for x, y in user]
    planner = init.planner
    for g in user[:100]:  # warm the caches (candidates, chain, compiled objects)
        init.get_goal(g)
    rows: dict[str, list[float]] = {}
    for _ in range(passes):
        runs = {
            "get_goal": per_call(init.get_goal, [(g,) for g in user], reps),
            "kernel": per_call(planner.answer_one, local, reps),
            "get_goals": batch(init.get_goals, goals),
            "paths": batch(init.paths, goals),
            "get_goals_arrays": batch(init.get_goals_arrays, goals),
        }
        for k, v in runs.items():
            rows.setdefault(k, []).append(v * 1e6)
    out = {k: statistics.median(v) for k, v in rows.items()}
    out["goals"] = len(user)
    out["cells"] = m.topology.n_cells
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--goals", type=int, default=3000)
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--passes", type=int, default=5)
    ap.add_argument("--maps", nargs="*", help="names to run (default: every paper map)")
    args = ap.parse_args()
    cols = ["get_goal", "kernel", "get_goals", "paths", "get_goals_arrays"]
    heads = " | ".join(f"{c} µs" for c in cols)
    print(f"| map | cells | goals | {heads} | get_goal / kernel |")
    print("|---" * (len(cols) + 4) + "|")
    for name, path, start in paper_maps():
        if args.maps and name not in args.maps:
            continue
        r = bench_map(path, start, args.goals, args.reps, args.passes)
        vals = " | ".join(f"{r[c]:.2f}" for c in cols)
        ratio = r["get_goal"] / r["kernel"]
        print(f"| {name} | {r['cells']} | {r['goals']} | {vals} | {ratio:.1f} |", flush=True)


if __name__ == "__main__":
    main()
