"""Time `cdt pairs --scen` on MovingAI scenarios against one SetInit per line, and Polyanya.

Usage: python bench/bench_pairs.py [--maps dao/lak519d ...] [--repeat N] [--cli-lines K]

For each map of ../shared/maps/real/movingai-polyanya (built pixel-exact, not timed):
- `cdt pairs MAP --scen SCEN` as a process, with --jobs 1 and with every core (median of
  ``--repeat`` runs; includes interpreter start and loading the compiled kernels);
- `Map.pairs(starts, goals, jobs=1)` in one process (no interpreter start);
- the same through a local Dask cluster of 2 worker processes (what a cluster adds);
- one SetInit + GetGoal per line, serially in one process (`Map.set_init(s).get_goal(g)`);
- one `cdt set-init` + `cdt get-goal` process pair per line, timed on the first ``--cli-lines``
  lines and scaled to the whole scenario (what the command line cost before `cdt pairs`);
- Polyanya's published per-query times (the ``Time`` column of ``<map>.polyanya.csv``, in
  microseconds on the benchmark authors' machine), and how far cdt's lengths are from its.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_MAPS = ("dao/lak519d", "da2/lt_gallowsprison_n", "bgmaps/AR0011SR")


def shared_folder() -> Path:
    """../shared beside the checkout (a worktree may sit one level deeper)."""
    for base in (ROOT.parent, ROOT.parent.parent):
        p = base / "shared" / "maps" / "real" / "movingai-polyanya"
        if p.is_dir():
            return p
    sys.exit("bench_pairs: ../shared/maps/real/movingai-polyanya not found")


def cdt(*args: str) -> tuple[float, subprocess.CompletedProcess]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    p = subprocess.run(
        [sys.executable, "-m", "cdt_cli", *args], capture_output=True, text=True, env=env
    )
    return time.perf_counter() - t0, p


def bench_map(folder: Path, name: str, repeat: int, cli_lines: int, tmp: Path) -> dict:
    import cdt_cli
    from cdt_cli.cli.pairs import read_scen

    map_file = folder / f"{name}.map"
    scen = folder / f"{name}.map.scen"
    m = cdt_cli.build_map(map_file, simplify=0)
    built = tmp / (map_file.stem + ".cdtmap")
    m.save(built)
    starts, goals = read_scen(str(scen))
    n = len(starts)
    runs = {}
    out = ""
    for label, jobs in (("jobs1", ["--jobs", "1"]), ("jobsN", [])):
        times = []
        for _ in range(repeat):
            t, p = cdt("pairs", str(built), "--scen", str(scen), *jobs)
            if p.returncode not in (0, 3):
                sys.exit(f"cdt pairs failed: {p.stderr}")
            times.append(t)
            out = p.stdout
        runs[label] = statistics.median(times)
    lengths = np.array([json.loads(line)["length"] or np.inf for line in out.splitlines()])

    m.set_init(tuple(starts[0]))  # load the compiled kernels before timing
    t0 = time.perf_counter()
    m.pairs(starts, goals, jobs=1)
    in_process = time.perf_counter() - t0
    on_dask = dask_time(m, starts, goals)
    t0 = time.perf_counter()
    for s, g in zip(starts.tolist(), goals.tolist(), strict=True):
        m.set_init(tuple(s)).get_goal(tuple(g))
    serial = time.perf_counter() - t0

    per_cli = []
    for s, g in zip(starts[:cli_lines].tolist(), goals[:cli_lines].tolist(), strict=True):
        init = tmp / "one.cdtinit"
        t1, _ = cdt("set-init", str(built), "--start", repr(s[0]), repr(s[1]), "-o", str(init))
        t2, _ = cdt("get-goal", str(init), "--goal", repr(g[0]), repr(g[1]))
        per_cli.append(t1 + t2)

    with open(folder / f"{map_file.stem}.polyanya.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    poly_us = np.array([float(r["Time"]) for r in rows])
    poly_len = np.array([float(r["Distance"]) for r in rows])
    ok = poly_len >= 0
    return {
        "map": name,
        "lines": n,
        "starts": len({tuple(s) for s in starts.tolist()}),
        "pairs_jobs1_s": runs["jobs1"],
        "pairs_jobsN_s": runs["jobsN"],
        "serial_s": serial,
        "in_process_s": in_process,
        "dask_s": on_dask,
        "cli_per_line_s": statistics.median(per_cli),
        "polyanya_median_us": float(np.median(poly_us)),
        "polyanya_total_ms": float(poly_us.sum() / 1e3),
        "max_len_diff": float(np.max(np.abs(lengths[ok] - poly_len[ok]))),
        "unreachable_agree": bool(np.array_equal(~np.isfinite(lengths), ~ok)),
    }


def dask_time(m, starts, goals) -> float:
    """``Map.pairs`` through a local Dask cluster of 2 worker processes (cluster start not
    timed; connecting, sending the map and the tasks are): the overhead a cluster adds."""
    try:
        from distributed import LocalCluster
    except ImportError:
        return float("nan")
    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        m.pairs(starts[:2], goals[:2], scheduler=cluster.scheduler_address)  # warm the workers
        t0 = time.perf_counter()
        m.pairs(starts, goals, scheduler=cluster.scheduler_address)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", nargs="+", default=list(DEFAULT_MAPS))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cli-lines", type=int, default=5)
    a = ap.parse_args()
    folder = shared_folder()
    cores = len(os.sched_getaffinity(0))
    print(
        "| map | lines (starts) | `cdt pairs` --jobs 1 s (ms/line) | `cdt pairs` "
        f"--jobs {cores} s (ms/line) | `Map.pairs` in-process s (ms/line) | "
        "`Map.pairs` on a local 2-worker Dask cluster s | "
        "SetInit per line, in-process s (ms/line) | "
        "set-init + get-goal processes per line s (whole scenario, estimated) | "
        "Polyanya us/query median (total ms) | max length diff to Polyanya |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.maps:
            r = bench_map(
                folder / name.split("/")[0], name.split("/")[1], a.repeat, a.cli_lines, Path(tmp)
            )
            n = r["lines"]
            print(
                f"| {r['map']} | {n} ({r['starts']}) "
                f"| {r['pairs_jobs1_s']:.2f} ({1e3 * r['pairs_jobs1_s'] / n:.2f}) "
                f"| {r['pairs_jobsN_s']:.2f} ({1e3 * r['pairs_jobsN_s'] / n:.2f}) "
                f"| {r['in_process_s']:.2f} ({1e3 * r['in_process_s'] / n:.2f}) "
                f"| {r['dask_s']:.2f} "
                f"| {r['serial_s']:.2f} ({1e3 * r['serial_s'] / n:.2f}) "
                f"| {r['cli_per_line_s']:.2f} ({r['cli_per_line_s'] * n:.0f}) "
                f"| {r['polyanya_median_us']:.1f} ({r['polyanya_total_ms']:.1f}) "
                f"| {r['max_len_diff']:.1e}"
                f"{'' if r['unreachable_agree'] else ' (unreachable lines differ)'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
