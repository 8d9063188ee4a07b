"""Benchmark cdt's three stages on the bundled, the authors' and real maps.

    python bench/bench_cdt.py            # all maps, prints a markdown table
    python bench/bench_cdt.py --quick    # fewer repeats, small maps only

Per map: build-map in-process and as a process (median of N), set-init per task start
(median), get-goal for one goal in-process (median over goals x repeats) and per goal in a
batch of 100,000, and `cdt get-goal` as a process against `python -c "import numpy, msgpack,
typer"`. The paper's C++ figures are quoted beside ours where it gives them.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import cdt_cli

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "maps"

# The paper's Table I (build) and SetInit means, in ms, for its four environments.
PAPER = {
    "cluttered": (19.7, 17.5),
    "trap": (9.2, 3.7),
    "maze": (15.4, 2.4),
    "museum": (397.2, 28.8),
}

# Tasks the authors published with their maps (../shared/maps/real/SOURCES.md), pixels.
AUTHORS = {
    "THPP/MESS.png": ((708, 281), [(368, 535), (116, 82), (129, 1161), (933, 1193)]),
    "THPP/TRAP.png": ((660, 958), [(435, 327), (306, 1177), (203, 58), (1168, 316)]),
    "THPP/GAME.png": ((1236, 1346), [(365, 1990), (443, 670), (1809, 655), (2108, 1562)]),
    "THPP/MAZE.png": ((1540, 1080), [(932, 631), (641, 1915), (1538, 190), (2186, 942)]),
    "kSNPP/MESS.png": ((1000, 1125), [(200, 150)]),
    "kSNPP/MAZE.png": ((1100, 2200), [(2360, 360)]),
    "kSNPP/GAME.png": ((180, 320), [(2400, 2350)]),
    "kSNPP/FLOOR.png": ((800, 1900), [(1300, 170)]),
}

REAL = [
    "ros/turtlebot3/noetic_turtlebot3_navigation/map.yaml",
    "ros/willow_garage/willow-2010-02-18-0.10.yaml",
    "ros/nav2_bringup/warehouse.yaml",
]


def median_time(fn, n: int) -> tuple[float, object]:
    out, ts = None, []
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def process_time(args: list[str], n: int) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(args, check=True, capture_output=True)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def cases(quick: bool) -> list[tuple[str, Path, tuple, list]]:
    found = []
    tasks_file = ROOT / "maps" / "tasks.json"
    if tasks_file.is_file():
        tasks = json.loads(tasks_file.read_text())
        for name, t in tasks.items():
            path = ROOT / "maps" / t["image"]
            if quick and name == "museum":
                continue
            found.append((name, path, tuple(t["start"]), [tuple(g) for g in t["goals"]]))
    if SHARED.is_dir():
        for rel, (start, goals) in AUTHORS.items():
            if quick and not rel.endswith("MESS.png"):
                continue
            found.append((f"authors {rel}", SHARED / "authors" / rel, start, goals))
        for rel in REAL[: 1 if quick else None]:
            found.append((rel.split("/")[-2], SHARED / "real" / rel, None, []))
    return found


def free_points(m: cdt_cli.Map, n: int, seed: int = 0) -> np.ndarray:
    b = np.asarray(m.user_bounds)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(b[:2], b[2:], (n * 50, 2))
    return pts[m.locate(pts) >= 0][:n]


def bench_map(name: str, path: Path, start, goals, reps: int, batch: int) -> dict:
    t_build, m = median_time(lambda: cdt_cli.build_map(path), reps)
    if start is None:
        pts = free_points(m, 5)
        start, goals = tuple(pts[0]), [tuple(p) for p in pts[1:]]
    elif m.frame.name == "world":
        start = tuple(m.frame.to_frame(np.array(start, float)))
    with tempfile.TemporaryDirectory() as d:
        mp, ip = Path(d) / "m.cdtmap", Path(d) / "m.cdtinit"
        m.save(mp)
        t_build_proc = process_time(
            ["cdt", "build-map", str(path), "-o", str(mp), "-q"], max(1, reps // 2)
        )
        m = cdt_cli.load_map(mp)
        start = m.snap(start)
        t_init, init = median_time(lambda: m.set_init(start), reps)
        init.save(ip)
        singles = []
        for g in goals:
            g = m.snap(g)
            for _ in range(50):
                t = time.perf_counter()
                init.get_goal(g)
                singles.append(time.perf_counter() - t)
        many = free_points(m, batch, seed=1)
        t_batch, _ = median_time(lambda: init.distances(many), max(1, reps // 2))
        g0 = m.snap(goals[0])
        t_query_proc = process_time(
            ["cdt", "get-goal", str(ip), "--goal", str(g0[0]), str(g0[1])], reps
        )
    t_import = process_time([sys.executable, "-c", "import numpy, msgpack, typer"], reps)
    s = m.meta["summary"]
    return {
        "map": name,
        "cells": s["cells"],
        "cutlines": s["cutlines"],
        "holes": s["holes"],
        "build_ms": t_build * 1e3,
        "build_process_ms": t_build_proc * 1e3,
        "set_init_ms": t_init * 1e3,
        "pieces": init.stats["pieces"],
        "get_goal_us": statistics.median(singles) * 1e6,
        "batch_us_per_goal": t_batch / max(len(many), 1) * 1e6,
        "query_process_ms": t_query_proc * 1e3,
        "import_baseline_ms": t_import * 1e3,
    }


def table(rows: list[dict]) -> str:
    head = (
        "| map | cells | cutlines | holes | build ms (process) | set-init ms | pieces | "
        "get-goal us | batch us/goal | get-goal process ms (import baseline) | paper "
        "build / set-init ms |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        paper = PAPER.get(r["map"])
        lines.append(
            f"| {r['map']} | {r['cells']} | {r['cutlines']} | {r['holes']} | "
            f"{r['build_ms']:.1f} ({r['build_process_ms']:.0f}) | {r['set_init_ms']:.1f} | "
            f"{r['pieces']} | {r['get_goal_us']:.1f} | {r['batch_us_per_goal']:.2f} | "
            f"{r['query_process_ms']:.0f} ({r['import_baseline_ms']:.0f}) | "
            f"{f'{paper[0]} / {paper[1]}' if paper else '-'} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats and maps")
    ap.add_argument("--json", action="store_true", help="print rows as JSON lines too")
    args = ap.parse_args()
    reps, batch = (3, 10_000) if args.quick else (5, 100_000)
    rows = []
    for name, path, start, goals in cases(args.quick):
        r = bench_map(name, path, start, goals, reps, batch)
        rows.append(r)
        print(json.dumps(r) if args.json else f"done {name}", file=sys.stderr, flush=True)
    print(table(rows))


if __name__ == "__main__":
    main()
