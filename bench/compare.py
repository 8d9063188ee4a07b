"""cdt against its peers (OMPL, extremitypathfinder, scikit-fmm) on the same free space.

    python bench/compare.py                      # full run (< 20 min on 2 cores)
    python bench/compare.py --quick              # fewer seeds, small caps, small maps
    python bench/compare.py --quick --maps trap  # one map

Writes the tables between the ``compare`` markers of ``--out`` (default docs/benchmarks.md,
the rest of the file is kept) and the plots to docs/images/bench_*.png beside it. Every
figure of a peer comes from the same run as the cdt figure it is divided by.
"""

from __future__ import annotations

import argparse
import datetime
import json
import multiprocessing
import os
import platform
import re
import statistics
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np

import cdt_cli

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers import fmm, free_raster, ompl_planners, visgraph  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "maps"
BEGIN, END = "<!-- compare:begin -->", "<!-- compare:end -->"

# The paper's Table III: rewiring triggers and independent obstacles.
PAPER_III = {"cluttered": (5437, 14), "trap": (44, 2), "maze": (32, 1), "museum": (962, 38)}

AUTHORS = {  # ../shared/maps/real/SOURCES.md, section "authors" (pixels)
    "THPP/MESS": ((708, 281), [(368, 535), (116, 82), (129, 1161), (933, 1193)]),
    "THPP/TRAP": ((660, 958), [(435, 327), (306, 1177), (203, 58), (1168, 316)]),
    "THPP/GAME": ((1236, 1346), [(365, 1990), (443, 670), (1809, 655), (2108, 1562)]),
    "THPP/MAZE": ((1540, 1080), [(932, 631), (641, 1915), (1538, 190), (2186, 942)]),
    "kSNPP/MESS": ((1000, 1125), [(200, 150)]),
    "kSNPP/MAZE": ((1100, 2200), [(2360, 360)]),
    "kSNPP/GAME": ((180, 320), [(2400, 2350)]),
    "kSNPP/FLOOR": ((800, 1900), [(1300, 170)]),
}

# Real maps with no published task: start and goals are drawn in free space (seeded).
REAL = {
    "turtlebot3_world": ROOT / "maps/real/turtlebot3_world/turtlebot3_world.yaml",
    "willow_garage": SHARED / "real/ros/willow_garage/willow-2010-02-18-0.10.yaml",
    "den501d": SHARED / "real/movingai/dao/den501d.map",
}

NOTES = {
    "cluttered": "Many independent obstacles (14) with gaps between them: each gap multiplies "
    "the homotopy classes, which is where the paper's rewiring triggers pile up. For a goal "
    "near the straight line, though, many classes are almost as short as the best one, so a "
    "sampler gets within 1% quickly.",
    "trap": "A trap around the start: the way out is a narrow opening on the far side, so a "
    "sampler's first paths leave by a poor route and its tree must grow through the opening "
    "before the cost can drop; cdt's Dijkstra over roots is indifferent to it.",
    "maze": "One obstacle (a maze): a single homotopy class per goal, but long corridors with "
    "many corners; every corner a sampled path rounds loosely costs length, so 1% is hard for "
    "samplers, while for cdt and the visibility graph only the corners count.",
    "museum": "A 9706 x 9706 building: the pixel count is what a grid method (FMM) pays for, "
    "the long wall outlines are what the visibility graph pays for (quadratic preparation); "
    "cdt works on the polygon corners only.",
    "authors THPP/MESS": "Cluttered, from the authors' THPP planner: small scattered obstacles.",
    "authors THPP/TRAP": "The authors' trap map: concave obstacles that catch straight lines.",
    "authors THPP/GAME": "A StarCraft-like map with long irregular outlines: many corners, "
    "hence the visibility graph's slow preparation.",
    "authors THPP/MAZE": "A maze: few obstacles, long corridors.",
    "authors kSNPP/MESS": "Cluttered, from the authors' kSNPP planner.",
    "authors kSNPP/MAZE": "A large maze (3300 x 2862) with a long single task.",
    "authors kSNPP/GAME": "Game-like map with the most outline corners of the authors' set.",
    "authors kSNPP/FLOOR": "A floor plan: rooms joined by doors (narrow gaps).",
    "turtlebot3_world": "The TurtleBot3 simulation world (a ROS map, pixel frame here): a "
    "hexagonal arena with nine pillars; small enough that FMM over its pixels is cheap.",
    "willow_garage": "A SLAM map of an office: hundreds of independent obstacles (furniture "
    "and scan noise) and gaps narrower than a pixel, where the pixel-centre raster of FMM "
    "joins or splits passages differently from the polygons (hence its large maximum error); "
    "too many corners for the visibility graph.",
    "den501d": "A MovingAI Dragon Age map: rooms and corridors with many small obstacles.",
}


def median_min_max(xs) -> tuple[float, float, float]:
    xs = [x for x in xs if x is not None and np.isfinite(x)]
    if not xs:
        return (np.nan, np.nan, np.nan)
    return statistics.median(xs), min(xs), max(xs)


def timed(fn, reps: int):
    ts, out = [], None
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return ts, out


def cases(quick: bool, only: list[str] | None) -> list[dict]:
    """Every map with its source, frame options and (possibly empty) task."""
    found = []
    tasks = json.loads((ROOT / "maps" / "tasks.json").read_text())
    for name, t in tasks.items():
        found.append(
            {
                "name": name,
                "path": ROOT / "maps" / t["image"],
                "start": t["start"],
                "goals": t["goals"],
                "kind": "paper",
                "big": name == "museum",
            }
        )
    for rel, (s, g) in AUTHORS.items():
        found.append(
            {
                "name": f"authors {rel}",
                "path": SHARED / "authors" / f"{rel}.png",
                "start": s,
                "goals": g,
                "kind": "authors",
                "big": True,
            }
        )
    for name, path in REAL.items():
        found.append(
            {
                "name": name,
                "path": path,
                "start": None,
                "goals": None,
                "kind": "real",
                "big": name == "willow_garage",
            }
        )
    found = [c for c in found if c["path"].is_file()]
    if only:
        found = [c for c in found if c["name"] in only or c["name"].split()[-1] in only]
    elif quick:
        found = [c for c in found if not c["big"]]
    return found


def draw_task(m, free: np.ndarray, n: int, seed: int = 0):
    """A start and goals at free pixel centres of the start's component (seeded)."""
    ys, xs = np.nonzero(free)
    rng = np.random.default_rng(seed)
    pts = np.c_[xs, ys][rng.choice(len(xs), 20 * n)] + 0.5
    cells = m.locate(pts)
    pts, comp = pts[cells >= 0], m.topology.cell_component[cells[cells >= 0]]
    main = np.bincount(comp).argmax()
    pts = pts[comp == main]
    return tuple(pts[0]), [tuple(p) for p in pts[1 : n + 1]]


_FREE: dict[str, np.ndarray] = {}


def ompl_worker(job):
    name, k, start, goal, planner, optimum, seed, cap = job
    return name, ompl_planners.run(_FREE[name], k, start, goal, planner, optimum, seed, cap)


def bench_map(case: dict, cfg: dict) -> tuple[dict, object]:
    """cdt, extremitypathfinder and FMM on one map; returns the row and the map's OMPL job."""
    frame = "pixel" if case["path"].suffix == ".yaml" else None
    reps = 1 if case["big"] else cfg["reps"]
    builds, m = timed(lambda: cdt_cli.build_map(case["path"], frame=frame), reps)
    tp = m.topology
    centre = free_raster(tp, 1, erode=False)
    if case["start"] is None:
        start, goals = draw_task(m, centre, 4)
    else:
        start = m.snap(tuple(case["start"]))
        goals = [m.snap(tuple(g)) for g in case["goals"]]
    inits, init = timed(lambda: m.set_init(start), reps)
    queries = []
    for g in goals:
        ts, _ = timed(lambda g=g: init.get_goal(g), 20)
        queries += ts
    lengths = np.array([init.get_goal(g).length for g in goals])
    row = {
        "map": case["name"],
        "kind": case["kind"],
        "size": centre.shape[::-1],
        "summary": m.meta["summary"],
        "stats": dict(init.stats),
        "start": start,
        "goals": goals,
        "lengths": lengths,
        "build": median_min_max(builds),
        "set_init": median_min_max(inits),
        "get_goal": median_min_max(queries),
        "all_init": median_min_max([b + i for b, i in zip(builds, inits, strict=True)]),
    }
    comp = int(tp.cell_component[m.locate([start])[0]])
    n_ring = sum(
        len(tp.ring(j)) for j in range(len(tp.ring_ptr) - 1) if tp.ring_component[j] == comp
    )
    if n_ring <= cfg["vg_max_vertices"]:
        vg = visgraph.run(tp, comp, start, goals)
        vg["max_rel"] = float(np.nanmax(np.abs(vg["lengths"] - lengths) / lengths))
        vg["shorter"] = int(np.sum(vg["lengths"] < lengths * (1 - 1e-9)))
        vg["invalid"] = int(np.sum(~vg["valid"]))
        row["visgraph"] = vg
    else:
        row["visgraph"] = {"skipped": f"{n_ring} ring vertices > {cfg['vg_max_vertices']}"}
    if centre.size <= cfg["fmm_max_pixels"]:
        t_fmm, field = fmm.run(centre, start)
        row["fmm"] = {"t": t_fmm, **fmm.errors(field, init.distances, start, 5000)}
    else:
        row["fmm"] = {"skipped": f"{centre.size / 1e6:.0f} M pixels"}
    del centre
    job = None
    if case["name"] in cfg["ompl_maps"]:
        k = 4 if max(row["size"]) <= 2500 else 1
        _FREE[case["name"]] = free_raster(tp, k)
        job = (case["name"], k, start, goals[0], lengths[0])
    return row, job


def run_ompl(jobs: list, cfg: dict) -> dict:
    """Every (map, planner, seed) in a fresh forked process (OMPL seeds once per process)."""
    work = [
        (name, k, s, g, p, opt, seed, cfg["cap"])
        for name, k, s, g, opt in jobs
        for p in ompl_planners.PLANNERS
        for seed in range(1, cfg["seeds"] + 1)
    ]
    out: dict = {}
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(cfg["workers"], maxtasksperchild=1) as pool:
        for name, r in pool.imap_unordered(ompl_worker, work):
            out.setdefault(name, {}).setdefault(r["planner"], []).append(r)
    return out


def fmt(x: float, unit: str = "ms") -> str:
    if x is None or not np.isfinite(x):
        return "–"
    v = x * {"ms": 1e3, "us": 1e6, "s": 1.0}[unit]
    return f"{v:.3g}"


def mmm(t, unit: str = "ms") -> str:
    if not np.isfinite(t[0]):
        return "–"
    return f"{fmt(t[0], unit)} ({fmt(t[1], unit)}–{fmt(t[2], unit)})"


def ratio(a: float, b: float) -> str:
    return f"{a / b:.3g}" if np.isfinite(a) and np.isfinite(b) and b > 0 else "–"


def machine() -> str:
    cpu = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    libs = ", ".join(
        f"{p} {metadata.version(p)}"
        for p in (
            "numpy",
            "shapely",
            "numba",
            "ompl",
            "extremitypathfinder",
            "scikit-fmm",
            "opencv-python-headless",
            "matplotlib",
        )
    )
    try:
        import psutil

        cores = f"{psutil.cpu_count(logical=False)} physical / {os.cpu_count()} logical cores"
        cores += f", {psutil.virtual_memory().total / 2**30:.0f} GiB RAM"
    except ImportError:
        cores = f"{os.cpu_count()} cores"
    return (
        f"{cpu}, {cores}, Python {platform.python_version()}, "
        f"{platform.system()} {platform.release()}; {libs}"
    )


def cdt_table(rows: list[dict]) -> str:
    out = [
        "| map | size | cells | holes | build ms | set-init ms | get-goal µs | AllInit ms |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        s = r["summary"]
        out.append(
            f"| {r['map']} | {r['size'][0]}×{r['size'][1]} | {s['cells']} | "
            f"{s['holes']} | {mmm(r['build'])} | {mmm(r['set_init'])} | "
            f"{mmm(r['get_goal'], 'us')} | {mmm(r['all_init'])} |"
        )
    return "\n".join(out)


def events_table(rows: list[dict]) -> str:
    out = [
        "| map | holes (paper) | envelope updates | pieces | encodings | windows | "
        "roots settled | paper's rewiring triggers |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        st, s = r["stats"], r["summary"]
        trig, holes = PAPER_III.get(r["map"], ("–", "–"))
        out.append(
            f"| {r['map']} | {s['holes']} ({holes}) | {st.get('envelope_updates')} | "
            f"{st.get('pieces')} | {st.get('encodings')} | {st.get('windows')} | "
            f"{st.get('roots_settled')} | {trig} |"
        )
    return "\n".join(out)


def peer_table(rows: list[dict]) -> str:
    out = [
        "| map | visgraph prepare ms | visgraph query ms | cdt/visgraph AllInit | "
        "cdt/visgraph query | visgraph max rel. diff | visgraph shorter than cdt | "
        "visgraph paths leaving free space | "
        "FMM s | cdt AllInit / FMM | FMM rel. error median (max) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        vg, f = r["visgraph"], r["fmm"]
        if "skipped" in vg:
            vcols = [f"skipped: {vg['skipped']}"] + ["–"] * 6
        else:
            vcols = [
                fmt(vg["t_prep"]),
                f"{fmt(vg['t_query'])} ({fmt(vg['t_query_min'])}–{fmt(vg['t_query_max'])})",
                ratio(r["all_init"][0], vg["t_prep"]),
                ratio(r["get_goal"][0], vg["t_query"]),
                f"{vg['max_rel']:.2e}",
                f"{vg['shorter']}/{len(vg['lengths'])}",
                f"{vg['invalid']}/{len(vg['lengths'])}",
            ]
        if "skipped" in f:
            fcols = [f"skipped: {f['skipped']}", "–", "–"]
        else:
            fcols = [
                fmt(f["t"], "s"),
                ratio(r["all_init"][0], f["t"]),
                f"{f['median_rel']:.2e} ({f['max_rel']:.2e})",
            ]
        out.append(f"| {r['map']} | " + " | ".join(vcols + fcols) + " |")
    return "\n".join(out)


def ompl_summary(runs: list[dict]) -> dict:
    ti = median_min_max([r["t_init"] for r in runs])
    t1 = median_min_max([r["t_1pct"] for r in runs])
    hit = sum(r["t_1pct"] is not None for r in runs)
    return {
        "t_init": ti,
        "t_1pct": t1,
        "hit": hit,
        "n": len(runs),
        "ratio": median_min_max([r["ratio"] for r in runs]),
    }


def ompl_table(rows: list[dict], ompl: dict, cap: float) -> str:
    out = [
        "| map | planner | t_init ms | t_1% ms (runs that reached it) | reached 1% | "
        f"cost / optimum after ≤ {cap:g} s | cdt AllInit / t_init | cdt AllInit / t_1% |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for p, runs in ompl.get(r["map"], {}).items():
            s = ompl_summary(runs)
            rt = s["ratio"]
            out.append(
                f"| {r['map']} | {p} | {mmm(s['t_init'])} | {mmm(s['t_1pct'])} | "
                f"{s['hit']}/{s['n']} | {rt[0]:.4f} ({rt[1]:.4f}–{rt[2]:.4f}) | "
                f"{ratio(r['all_init'][0], s['t_init'][0])} | "
                f"{ratio(r['all_init'][0], s['t_1pct'][0])} |"
            )
    return "\n".join(out)


def map_notes(rows: list[dict], ompl: dict) -> str:
    out = []
    for r in rows:
        st, s = r["stats"], r["summary"]
        text = [f"### {r['map']}", ""]
        if r["map"] in NOTES:
            text.append(NOTES[r["map"]])
        text.append(
            f"cdt: {s['cells']} cells, {s['holes']} independent obstacle(s), "
            f"{st.get('envelope_updates')} envelope updates, {st.get('pieces')} pieces, "
            f"{st.get('encodings')} encodings; AllInit {fmt(r['all_init'][0])} ms, one goal "
            f"{fmt(r['get_goal'][0], 'us')} µs."
        )
        if r["map"] in PAPER_III:
            trig, holes = PAPER_III[r["map"]]
            text.append(f"The paper counts {trig} rewiring triggers and {holes} obstacle(s).")
        if r["map"] in ompl:
            parts = []
            for p, runs in ompl[r["map"]].items():
                sm = ompl_summary(runs)
                parts.append(
                    f"{p} reached 1% in {sm['hit']}/{sm['n']} runs "
                    f"(median t_init {fmt(sm['t_init'][0])} ms)"
                )
            text.append("OMPL: " + "; ".join(parts) + ".")
        vg, f = r["visgraph"], r["fmm"]
        if "skipped" not in vg:
            text.append(
                f"extremitypathfinder prepares in {fmt(vg['t_prep'])} ms and answers in "
                f"{fmt(vg['t_query'])} ms (cdt's AllInit is "
                f"{ratio(r['all_init'][0], vg['t_prep'])}×, its query "
                f"{ratio(r['get_goal'][0], vg['t_query'])}× of that)."
            )
        if "skipped" not in f:
            text.append(
                f"FMM takes {fmt(f['t'], 's')} s for the field, median error "
                f"{f['median_rel']:.1e}, max {f['max_rel']:.1e}."
            )
        if "skipped" not in vg and vg["max_rel"] > 1e-6:
            text.append(
                f"extremitypathfinder's lengths differ by up to {vg['max_rel']:.1%}; "
                f"{vg['shorter']} of its paths are shorter than cdt's optimum and "
                f"{vg['invalid']} of {len(vg['lengths'])} leave the free space "
                "(a segment not covered by the polygons)."
            )
        out.append(text[0] + "\n\n" + " ".join(text[2:]))
    return "\n\n".join(out)


def plots(rows: list[dict], ompl: dict, images: Path) -> list[str]:
    """Bar charts: times per map (cdt vs peers) and OMPL's times to 1% against cdt."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images.mkdir(parents=True, exist_ok=True)
    names = [r["map"] for r in rows]
    series = {
        "cdt AllInit": [r["all_init"][0] for r in rows],
        "cdt get-goal": [r["get_goal"][0] for r in rows],
        "visgraph prepare": [r["visgraph"].get("t_prep", np.nan) for r in rows],
        "visgraph query": [r["visgraph"].get("t_query", np.nan) for r in rows],
        "FMM field": [r["fmm"].get("t", np.nan) for r in rows],
    }
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(names) + 2), 4.5))
    w = 0.8 / len(series)
    for i, (label, ys) in enumerate(series.items()):
        ax.bar(np.arange(len(names)) + i * w, ys, w, label=label)
    ax.set_yscale("log")
    ax.set_ylabel("seconds (median)")
    ax.set_xticks(np.arange(len(names)) + 0.4, names, rotation=40, ha="right", fontsize=8)
    ax.legend(fontsize=8, ncol=len(series), loc="lower center", bbox_to_anchor=(0.5, 1.0))
    fig.tight_layout()
    fig.savefig(images / "bench_times.png", dpi=110)
    plt.close(fig)
    made = ["bench_times.png"]
    omaps = [r for r in rows if r["map"] in ompl]
    if omaps:
        fig, ax = plt.subplots(figsize=(7, 4.5))
        planners = list(ompl_planners.PLANNERS)
        w = 0.8 / (2 * len(planners) + 1)
        x = np.arange(len(omaps))
        ax.bar(x, [r["all_init"][0] for r in omaps], w, label="cdt AllInit", color="k")
        for i, p in enumerate(planners):
            s = [ompl_summary(ompl[r["map"]].get(p, [])) for r in omaps]
            ax.bar(x + (2 * i + 1) * w, [v["t_init"][0] for v in s], w, label=f"{p} t_init")
            ax.bar(
                x + (2 * i + 2) * w, [v["t_1pct"][0] for v in s], w, label=f"{p} t_1%", hatch="//"
            )
        ax.set_yscale("log")
        ax.set_ylabel("seconds (median; missing bar: 1% never reached)")
        ax.set_xticks(x + 0.4, [r["map"] for r in omaps])
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(images / "bench_ompl.png", dpi=110)
        plt.close(fig)
        made.append("bench_ompl.png")
    return made


def report(rows, ompl, cfg, command, started, seconds, images) -> str:
    img = "\n".join(f"![{p}](images/{p})" for p in images)
    return f"""{BEGIN}
## Comparison with the paper's peers

Made by `{command}` on {started:%Y-%m-%d %H:%M} UTC in {seconds / 60:.1f} min.
Machine: {machine()}.
Times are medians with (min–max); ratios are cdt / peer (below 1: cdt is faster), from the
same run. cdt runs in-process (after one warm-up build) with its defaults (`--simplify` 1 px,
no inflation); repeats: build and set-init {cfg["reps"]}× (1× on the museum, the authors' and
Willow Garage maps), get-goal 20× per goal.

### How the peers see cdt's free space

Every peer works on cdt's conservative polygons (the convex cells of the built map), not on
the image, so all answer the same question.
- **OMPL** ({cfg["seeds"]} seeds, {cfg["cap"]:g} s cap, first goal of the task; on
  {", ".join(sorted(cfg["ompl_maps"]))} only, to keep the whole run under 20 minutes): a 2D
  `RealVectorStateSpace` over the map's bounds, path-length objective. The cells are filled
  into a boolean grid with 4 sub-cells per pixel (1 on maps over 2500 px), then eroded by one
  sub-cell, so every free sub-cell lies inside cdt's free space. A state is valid when its
  sub-cell is free; a motion when every sample along it, spaced half a sub-cell (⅛ px), is
  (a numba function called from a Python `MotionValidator`). t_init is the first time the
  planner's best cost is finite, t_1% the first time it is ≤ 1.01 × cdt's optimum, both read
  from the planner's termination condition at every iteration; runs stop at t_1% or the cap.
  PRM* has no cost accessor in the Python bindings: it runs twice, once until its first
  solution and once with the objective's cost threshold at 1.01 × optimum (it returns as soon
  as the threshold is met). Each run is a fresh process (OMPL's seed is set once per
  process); {cfg["workers"]} in parallel. The validity checks go through Python, so OMPL is
  slower here than in C++; the erosion costs OMPL up to a quarter pixel of clearance (a
  pixel on the museum), so its paths can be that much longer at each corner they round.
- **extremitypathfinder** (a Python library): the exterior and hole rings of the start's
  component from `m.topology` (`store` with `validate=False`, which also prepares), then
  `find_shortest_path` per goal. Maps with more than {cfg["vg_max_vertices"]} ring vertices
  are skipped (its preparation is quadratic and takes minutes there). Its answers are
  checked: a path that leaves the polygons (shapely `covers`, 1e-7 tolerance) is counted.
  Such paths are a known weakness of the library where a path runs along hole edges and
  slips through vertices (jannikmi/extremitypathfinder issues #84, #47); the input rings
  here are valid, without repeated or collinear vertices.
- **scikit-fmm**: the cells sampled at pixel centres (free pixels), `skfmm.distance` (2nd order)
  from a 1.5 px circle around the start; relative error against cdt's exact
  `init.distances` at 5000 random free pixel centres more than 10 px from the start. Maps over
  {cfg["fmm_max_pixels"] / 1e6:.0f} M pixels are skipped.

### cdt

{cdt_table(rows)}

### Homotopy-relevant events (init.stats) next to the paper's Table III

cdt does not rewire: its Dijkstra over roots settles each root once, and the work the paper
spends on rewiring shows up as envelope updates (a root improving part of a cutline) and
pieces (the kept parts). The paper's counts are given for scale, not as equal quantities.

{events_table(rows)}

### OMPL

{ompl_table(rows, ompl, cfg["cap"]) if ompl else "Not run."}

### extremitypathfinder and scikit-fmm

{peer_table(rows)}

{img}

### Per map

{map_notes(rows, ompl)}
{END}"""


def write(out: Path, section: str) -> None:
    text = out.read_text() if out.is_file() else "# Benchmarks\n"
    if BEGIN in text and END in text:
        text = re.sub(
            re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: section, text, flags=re.S
        )
    else:
        text = text.rstrip() + "\n\n" + section + "\n"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer seeds, small caps, small maps")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md")
    ap.add_argument("--maps", nargs="+", help="only these maps (names as in the tables)")
    a = ap.parse_args(argv)
    cfg = {
        "reps": 1 if a.quick else 3,
        "seeds": 2 if a.quick else 10,
        "cap": 1.0 if a.quick else 10.0,
        "workers": 2,
        "vg_max_vertices": 600 if a.quick else 2500,
        "fmm_max_pixels": 30e6 if a.quick else 100e6,
        "ompl_maps": {"trap", "maze", "den501d"}
        if a.quick
        else {"cluttered", "trap", "maze", "museum"},
    }
    if a.maps:  # a restricted run exercises OMPL on every map it names
        cfg["ompl_maps"] = {c["name"] for c in cases(a.quick, a.maps)}
    command = "python bench/compare.py" + "".join(
        f" {x}" for x in (sys.argv[1:] if argv is None else argv)
    )
    started, t0 = datetime.datetime.now(datetime.timezone.utc), time.perf_counter()
    rows, jobs = [], []
    todo = cases(a.quick, a.maps)
    for case in todo:
        print(f"{case['name']} ...", file=sys.stderr, flush=True)
        row, job = bench_map(case, cfg)
        rows.append(row)
        if job:
            jobs.append(job)
    print("OMPL ...", file=sys.stderr, flush=True)
    ompl = run_ompl(jobs, cfg) if jobs else {}
    images = plots(rows, ompl, a.out.parent / "images")
    write(a.out, report(rows, ompl, cfg, command, started, time.perf_counter() - t0, images))
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
