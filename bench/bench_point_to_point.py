"""Time cdt's point-to-point search on MovingAI scenarios, line by line, beside Polyanya.

Usage: python bench/bench_point_to_point.py [--polyanya-src DIR] [--maps da2/ht_keep ...]
       [--lines N] [--repeat R] [--landmarks K] [--instructions]

``--polyanya-src DIR``: a checkout of the EHL repository (github goldi1027/EHL, which holds
Polyanya's MIT C++ and the authors' merged meshes under dataset/merged-mesh/<suite>/); its
sources and bench/peers/polyanya_driver.cpp are compiled with ``g++ -O3`` into a temporary
folder (nothing of Polyanya's is kept here), and Polyanya then runs on the same scenario lines
in the same run, best of ``--repeat`` per line, its lengths compared with cdt's. The two
alternate over ``--rounds`` passes of every line (each line's best over all of them, and each
round's own ratio of medians beside it), so that a shared machine whose speed drifts during
the run moves both.

For each map (``<suite>/<name>`` under tests/data/movingai-polyanya or
../shared/maps/real/movingai-polyanya, built pixel-exact with ``--simplify 0``, not timed), on
the last ``--lines`` scenario lines (the longest buckets), after the map's ``--landmarks``
landmarks are built (``Map.use_landmarks``, default 4, 0 for none: what a map does by itself
after 1,000 queries; one SetInit each, the "landmarks ms" column, not in the per-query times,
as Polyanya's mesh loading is not in its):

- ``Map.point_to_point.length(s, g)``: the compiled search alone (best of ``--repeat``);
- ``Map.path(s, g)``: the public call, with the traced path in the map's frame;
- ``Map.set_init(s).get_goal(g)``: a whole SetInit per line (what ``Map.pairs`` did), on the
  first 20 lines only;
- Polyanya built from ``--polyanya-src`` (this machine, this run), and Polyanya's per-query
  time as published beside the scenario (the ``Time`` column of ``<map>.polyanya.csv``,
  microseconds on its authors' machine), and the largest relative difference of cdt's lengths
  from Polyanya's (from this run's Polyanya when built, else the published ones).

Prints one row per map (medians, microseconds) and the ratio cdt / Polyanya.

``--instructions`` (with ``--polyanya-src``; needs valgrind) counts instead the machine
instructions both searches execute on the same lines, under callgrind: cdt's compiled
``Search.run`` against Polyanya's ``SearchInstance::search`` (point location included in both).
A count does not move with the load of a shared machine, so its ratio can be compared across
runs where the timings cannot. Beside it, the conditional branches callgrind's predictor
model mispredicts (``--branch-sim``): each costs some 15 cycles, which instructions ignore.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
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


def build_polyanya(src: Path, tmp: Path) -> Path:
    """Compile Polyanya from the checkout ``src`` with the driver, into ``tmp``."""
    units = ["search/searchinstance.cpp", "search/expansion.cpp", "structs/mesh.cpp"]
    units += ["structs/graph.cpp", "helpers/geometry.cpp", "helpers/timer.cpp"]
    include = ["structs", "search", "helpers", "hub_label_structs", "boost_1_64_0"]
    exe = tmp / "polyanya_driver"
    cmd = ["g++", "-O3", "-w", "-std=c++17", *(f"-I{src / d}" for d in include)]
    cmd += [str(ROOT / "bench" / "peers" / "polyanya_driver.cpp"), *(str(src / u) for u in units)]
    subprocess.run([*cmd, "-o", str(exe)], check=True)
    return exe


def run_polyanya(exe: Path, mesh: Path, cases, repeat: int) -> tuple[list[float], list[float]]:
    """(lengths, microseconds) of Polyanya on the cases (inf where it finds no path)."""
    queries = "".join(f"{s[0]} {s[1]} {g[0]} {g[1]}\n" for s, g, _ in cases)
    out = subprocess.run(
        [str(exe), str(mesh), str(repeat)], input=queries, capture_output=True, text=True,
        check=True,
    ).stdout.split()  # fmt: skip
    lengths = [float(v) if float(v) >= 0 else float("inf") for v in out[0::2]]
    return lengths, [float(v) for v in out[1::2]]


def published_times(map_path: Path) -> list[float]:
    stem = map_path.name.removesuffix(".map")
    with open(map_path.with_name(stem + ".polyanya.csv"), newline="") as f:
        return [float(row["Time"]) for row in csv.DictReader(f)]


def callgrind(cmd: list[str], toggle: str, stdin: str | None = None) -> dict[str, int]:
    """Instructions (``Ir``) and mispredicted conditional branches (``Bcm``, callgrind's
    branch predictor model) inside the functions matching ``toggle`` while ``cmd`` runs."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(
            ["valgrind", "--tool=callgrind", "--branch-sim=yes", f"--callgrind-out-file={out}",
             f"--toggle-collect={toggle}", *cmd],
            input=stdin, capture_output=True, text=True, check=True,
        )  # fmt: skip
        events = None
        for line in out.read_text().splitlines():
            if line.startswith("events:"):
                events = line.split()[1:]
            if line.startswith("summary:") and events:
                return dict(zip(events, map(int, line.split()[1:]), strict=False))
    raise RuntimeError("callgrind wrote no summary")


def run_cdt_lines(name: str, lines: int, landmarks: int) -> None:
    """The compiled search once on each of the map's last ``lines`` lines (for callgrind)."""
    from movingai_scen import load_cases

    import cdt_cli

    map_path = find_map(name)
    m = cdt_cli.build_map(map_path, simplify=0)
    m.use_landmarks(landmarks)
    p2p = m.point_to_point
    for s, g, _ in load_cases(map_path)[1][-lines:]:
        p2p.length(s, g)


def count_instructions(name: str, lines: int, landmarks: int, polyanya: tuple) -> dict:
    """Instructions per query of cdt's search and of Polyanya's on the same lines."""
    from movingai_scen import load_cases

    exe, src = polyanya
    suite, stem = name.split("/")
    mesh = src / "dataset" / "merged-mesh" / suite / f"{stem}-merged.mesh"
    cases = load_cases(find_map(name))[1][-lines:]
    queries = "".join(f"{s[0]} {s[1]} {g[0]} {g[1]}\n" for s, g, _ in cases)
    me = [sys.executable, __file__, "--run-lines", name, "--lines", str(lines)]
    me += ["--landmarks", str(landmarks)]
    cdt = callgrind(me, "*Search*run*")
    peer = callgrind([str(exe), str(mesh), "1"], "polyanya::SearchInstance::search()", queries)
    n = len(cases)
    return {
        "map": name, "lines": n, "cdt": cdt["Ir"] / n, "polyanya": peer["Ir"] / n,
        "cdt_miss": cdt["Bcm"] / n, "polyanya_miss": peer["Bcm"] / n,
    }  # fmt: skip


def best_of(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_map(
    name: str, lines: int, repeat: int, rounds: int, landmarks: int, polyanya: tuple | None
) -> dict:
    """One map's row. With Polyanya, ``rounds`` alternating passes (Polyanya over every line,
    then cdt's search over every line) and each line's best over all of them, so that a
    shared machine slowing down mid-run slows both; each round's own ratio is kept too."""
    from movingai_scen import load_cases

    import cdt_cli

    map_path = find_map(name)
    m = cdt_cli.build_map(map_path, simplify=0)
    _, cases = load_cases(map_path)
    poly_us = published_times(map_path)[-lines:]
    cases = cases[-lines:]
    p2p = m.point_to_point
    t0 = time.perf_counter()
    m.use_landmarks(landmarks)
    landmark_ms = 1e3 * (time.perf_counter() - t0)
    m.path(cases[0][0], cases[0][1])  # build the workspace before timing
    mesh = None
    if polyanya is not None:
        exe, src = polyanya
        suite, stem = name.split("/")
        mesh = src / "dataset" / "merged-mesh" / suite / f"{stem}-merged.mesh"
    kernel = [float("inf")] * len(cases)
    peer = [float("inf")] * len(cases)
    starts = np.array([s for s, _, _ in cases], dtype=float)
    goals = np.array([g for _, g, _ in cases], dtype=float)
    lengths, ratios, in_order, in_order_ratios = None, [], [np.inf, np.inf], []
    for _ in range(rounds if mesh is not None else 1):
        if mesh is not None:
            lengths, us = run_polyanya(exe, mesh, cases, repeat)
            peer = [min(a, b) for a, b in zip(peer, us, strict=True)]
            # each line once, in order, the second time through in one process
            _, once = run_polyanya(exe, mesh, cases + cases, 1)
            peer_once = statistics.fmean(once[len(cases) :])
            in_order[1] = min(in_order[1], peer_once)
        this = [best_of(lambda s=s, g=g: p2p.length(s, g), repeat) for s, g, _ in cases]
        kernel = [min(a, b) for a, b in zip(kernel, this, strict=True)]
        t0 = time.perf_counter()
        m.lengths(starts, goals)
        cdt_once = 1e6 * (time.perf_counter() - t0) / len(cases)
        in_order[0] = min(in_order[0], cdt_once)
        if mesh is not None:
            ratios.append(1e6 * statistics.median(this) / statistics.median(us))
            in_order_ratios.append(cdt_once / peer_once)
    if lengths is not None:
        cases = [(s, g, w) for (s, g, _), w in zip(cases, lengths, strict=True)]
    public, worst = [], 0.0
    for s, g, want in cases:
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
        "landmarks": landmark_ms,
        "kernel": 1e6 * statistics.median(kernel),
        "path": 1e6 * statistics.median(public),
        "setinit": 1e6 * statistics.median(setinit),
        "published": statistics.median(poly_us),
        "polyanya": statistics.median(peer) if mesh is not None else None,
        "ratios": ratios,
        "in_order": in_order,
        "in_order_ratios": in_order_ratios,
        "worst": worst,
    }


def figure(v: float, unit: str = "") -> str:
    """A figure of the in-order columns ("-" where there is none: no Polyanya)."""
    return f"{v:.1f}{unit}" if np.isfinite(v) else "-"


def spread(ratios: list[float]) -> str:
    """The rounds' own ratios, smallest to largest ("-" without Polyanya)."""
    return f"{min(ratios):.1f}-{max(ratios):.1f}x" if ratios else "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--polyanya-src", type=Path, help="a checkout of github goldi1027/EHL")
    ap.add_argument("--maps", nargs="+", default=list(DEFAULT_MAPS))
    ap.add_argument("--lines", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3, help="alternating passes with Polyanya")
    ap.add_argument("--landmarks", type=int, default=4, help="landmarks built first (0: none)")
    ap.add_argument("--instructions", action="store_true", help="count instructions (valgrind)")
    ap.add_argument("--run-lines", metavar="MAP", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.run_lines:
        run_cdt_lines(args.run_lines, args.lines, args.landmarks)
        return
    if args.instructions and args.polyanya_src is None:
        sys.exit("bench_point_to_point: --instructions needs --polyanya-src")
    with tempfile.TemporaryDirectory() as tmp:
        polyanya = None
        if args.polyanya_src is not None:
            polyanya = (build_polyanya(args.polyanya_src.resolve(), Path(tmp)), args.polyanya_src)
        if args.instructions:
            print(
                "| map | lines | cdt instructions / query | Polyanya's | ratio | "
                "cdt mispredicted branches / query | Polyanya's | ratio |"
            )
            print("|---|---|---|---|---|---|---|---|")
            for name in args.maps:
                r = count_instructions(name, args.lines, args.landmarks, polyanya)
                print(
                    f"| {r['map']} | {r['lines']} | {r['cdt']:,.0f} | {r['polyanya']:,.0f} | "
                    f"{r['cdt'] / r['polyanya']:.2f}x | {r['cdt_miss']:,.0f} | "
                    f"{r['polyanya_miss']:,.0f} | {r['cdt_miss'] / r['polyanya_miss']:.2f}x |",
                    flush=True,
                )
            return
        print(
            "| map | lines | landmarks ms | cdt search µs | cdt Map.path µs | SetInit+GetGoal µs | "
            "Polyanya µs (this run) | Polyanya µs (published) | search / Polyanya | "
            "rounds' ratios | in order: cdt µs | Polyanya µs | cdt / Polyanya | rounds' ratios "
            "| max rel. diff |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for name in args.maps:
            r = bench_map(name, args.lines, args.repeat, args.rounds, args.landmarks, polyanya)
            peer = r["polyanya"] if r["polyanya"] is not None else r["published"]
            here = f"{r['polyanya']:.1f}" if r["polyanya"] is not None else "-"
            cdt_once, peer_once = r["in_order"]  # Polyanya's inf without it
            once_ratio = cdt_once / peer_once if np.isfinite(peer_once) else np.nan
            print(
                f"| {r['map']} | {r['lines']} | {r['landmarks']:.1f} | {r['kernel']:.1f} | "
                f"{r['path']:.1f} | "
                f"{r['setinit']:,.0f} | {here} | {r['published']:.1f} | "
                f"{r['kernel'] / peer:.1f}x | {spread(r['ratios'])} | {cdt_once:.1f} | "
                f"{figure(peer_once)} | {figure(once_ratio, 'x')} | "
                f"{spread(r['in_order_ratios'])} | {r['worst']:.1e} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
