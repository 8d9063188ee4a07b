"""Time cdt's point-to-point search on MovingAI scenarios, line by line, beside Polyanya.

Usage: python bench/bench_point_to_point.py [--maps da2/ht_keep ...] [--lines N] [--repeat R]

For each map (``<suite>/<name>`` under tests/data/movingai-polyanya or
../shared/maps/real/movingai-polyanya, built pixel-exact with ``--simplify 0``, not timed), on
the last ``--lines`` scenario lines (the longest buckets):

- ``Map.point_to_point.length(s, g)``: the compiled search alone (best of ``--repeat``);
- ``Map.path(s, g)``: the public call, with the traced path in the map's frame;
- ``Map.set_init(s).get_goal(g)``: a whole SetInit per line (what ``Map.pairs`` did), on the
  first 20 lines only;
- Polyanya's per-query time as published beside the scenario (the ``Time`` column of
  ``<map>.polyanya.csv``, microseconds on its authors' machine: not this machine, not this
  run), and the largest relative difference of cdt's lengths from Polyanya's.

Prints one row per map (medians, microseconds) and the ratio cdt / Polyanya.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
DEFAULT_MAPS = ("dao/den403d", "da2/ht_keep", "bgmaps/AR0306SR", "sc1/IceFloes")


def find_map(name: str) -> Path:
    for base in (
        ROOT / "tests" / "data" / "movingai-polyanya",
        ROOT.parent / "shared" / "maps" / "real" / "movingai-polyanya",
        ROOT.parent.parent / "shared" / "maps" / "real" / "movingai-polyanya",
    ):
        if (base / f"{name}.map").is_file():
            return base / f"{name}.map"
    sys.exit(f"bench_point_to_point: {name}.map not found")


def published_times(map_path: Path) -> list[float]:
    stem = map_path.name.removesuffix(".map")
    with open(map_path.with_name(stem + ".polyanya.csv"), newline="") as f:
        return [float(row["Time"]) for row in csv.DictReader(f)]


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_map(name: str, lines: int, repeat: int) -> dict:
    from movingai_scen import load_cases

    import cdt_cli

    map_path = find_map(name)
    m = cdt_cli.build_map(map_path, simplify=0)
    _, cases = load_cases(map_path)
    poly_us = published_times(map_path)[-lines:]
    cases = cases[-lines:]
    p2p = m.point_to_point
    m.path(cases[0][0], cases[0][1])  # build the workspace before timing
    kernel, public, worst = [], [], 0.0
    for s, g, want in cases:
        kernel.append(best_of(lambda s=s, g=g: p2p.length(s, g), repeat))
        public.append(best_of(lambda s=s, g=g: m.path(s, g), repeat))
        got = p2p.length(s, g)[1]
        if np.isfinite(want):
            worst = max(worst, abs(got - want) / want)
        elif np.isfinite(got):
            worst = float("inf")
    setinit = [best_of(lambda s=s, g=g: m.set_init(s).get_goal(g), 1) for s, g, _ in cases[:20]]
    return {
        "map": name,
        "lines": len(cases),
        "kernel": 1e6 * statistics.median(kernel),
        "path": 1e6 * statistics.median(public),
        "setinit": 1e6 * statistics.median(setinit),
        "polyanya": statistics.median(poly_us),
        "worst": worst,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", nargs="+", default=list(DEFAULT_MAPS))
    ap.add_argument("--lines", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(
        "| map | lines | cdt search µs | cdt Map.path µs | SetInit+GetGoal µs | "
        "Polyanya µs (published) | search / Polyanya | max rel. diff |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name in args.maps:
        r = bench_map(name, args.lines, args.repeat)
        print(
            f"| {r['map']} | {r['lines']} | {r['kernel']:.1f} | {r['path']:.1f} | "
            f"{r['setinit']:,.0f} | {r['polyanya']:.1f} | {r['kernel'] / r['polyanya']:.1f}x | "
            f"{r['worst']:.1e} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
