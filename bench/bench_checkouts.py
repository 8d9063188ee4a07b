"""Two checkouts side by side: set-init, one goal, a batch and the distance field, in CPU time.

    python bench/bench_checkouts.py BEFORE AFTER [--rounds 4]

Each checkout (a directory with its kernels built in place) is timed in its own process with
``PYTHONPATH`` on it, in alternating rounds, so that load on a shared machine hits both alike;
CPU time (``time.process_time``) rather than wall time, for the same reason. Prints per map and
measure the minimum and median over the rounds of each round's median, and the ratio of the
minima (AFTER / BEFORE).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

MAPS = ("cluttered", "trap", "maze")
MEASURES = ("set_init_ms", "goal_us", "batch_us", "field_ms")


def measure(root: Path) -> dict:
    """One round in this process (the checkout on sys.path): per map, per measure, a median."""
    import numpy as np

    import cdt_cli

    tasks = json.loads((root / "maps" / "tasks.json").read_text())
    out = {}
    for name in MAPS:
        m = cdt_cli.build_map(root / "maps" / tasks[name]["image"])
        out[name] = _measure_map(m, tasks[name], np)
    return out


def _cpu(fn, n: int, per: int = 1) -> float:
    """Median CPU seconds of ``fn()`` over n calls, divided by ``per``."""
    ts = []
    for _ in range(n):
        t = time.process_time()
        fn()
        ts.append((time.process_time() - t) / per)
    return statistics.median(ts)


def _measure_map(m, task: dict, np) -> dict:
    start = tuple(task["start"])
    init = m.set_init(start)
    goals = [tuple(g) for g in task["goals"]]
    b = m.topology.bounds
    pts = np.random.default_rng(0).uniform(b[:2], b[2:], (20_000, 2))
    return {
        "set_init_ms": _cpu(lambda: m.set_init(start), 15) * 1e3,
        "goal_us": _cpu(lambda: [init.get_goal(g) for g in goals], 30, len(goals)) * 1e6,
        "batch_us": _cpu(lambda: init.distances(pts), 5, len(pts)) * 1e6,
        "field_ms": _cpu(init.distance_field, 3) * 1e3,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(measure(args.child)))
        return
    runs: dict[str, list[dict]] = {"before": [], "after": []}
    for _ in range(args.rounds):
        for key in ("before", "after"):
            root = getattr(args, key).resolve()
            env = {**os.environ, "PYTHONPATH": str(root)}
            cmd = [sys.executable, __file__, str(root), str(root), "--child", str(root)]
            line = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
            runs[key].append(json.loads(line.stdout))
    print("| map | measure | before min (median) | after min (median) | after / before |")
    print("|---|---|---|---|---|")
    for name in MAPS:
        for k in MEASURES:
            b = [r[name][k] for r in runs["before"]]
            a = [r[name][k] for r in runs["after"]]
            print(
                f"| {name} | {k} | {min(b):.2f} ({statistics.median(b):.2f}) "
                f"| {min(a):.2f} ({statistics.median(a):.2f}) | {min(a) / min(b):.2f} |"
            )


if __name__ == "__main__":
    main()
