"""Time the exact distance field against scikit-fmm's approximate one on the same raster.

Usage: python bench/bench_distance_field.py [--repeat N] [--parts small big museum]

For each bundled 1000 x 1000 map (start from maps/tasks.json): the median time of
``distance_field`` and of ``skfmm.distance`` (fast marching on the same occupancy, obstacles
masked, zero level set a 1-pixel circle round the start) and their ratio, plus how far the
approximate field is from the exact one. Then a 4000 x 4000 map (the cluttered map upscaled x4,
nearest neighbour), a 4000 x 4000 crop of the museum (rows 2850-6850, columns 0-4000: the
start's corridor end and parts of five rooms) next to scikit-fmm (target: exact <= 0.25x
skfmm), and the whole 9706 x 9706 museum (exact only; target <= 5 s).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from cdt_cli.api import build_map
from cdt_cli.planning.field import distance_field

MAPS = Path(__file__).resolve().parents[1] / "maps"
PARTS = ("small", "big", "museum")


def median_time(fn, repeat: int) -> tuple[float, float, object]:
    """Median wall and CPU (all threads) seconds of ``fn``, and its last result."""
    times, cpu, out = [], [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(times), statistics.median(cpu), out


def fmm_field(blocked: np.ndarray, start: tuple[float, float]):
    """scikit-fmm's travel distance from the start on the raster (None without skfmm)."""
    try:
        import skfmm
    except ImportError:
        return None
    h, w = blocked.shape
    ys, xs = np.mgrid[0:h, 0:w] + 0.5
    phi = np.hypot(xs - start[0], ys - start[1]) - 1.0
    return lambda: skfmm.distance(np.ma.MaskedArray(phi, blocked)) + 1.0


def bench_map(name: str, image: Path, start, repeat: int, *, fmm: bool = True) -> None:
    m = build_map(image)
    init = m.set_init(start)
    distance_field(init)  # warm caches (candidate columns, allocator)
    t_exact, c_exact, exact = median_time(lambda: distance_field(init), repeat)
    blocked = cv2.imread(str(image), cv2.IMREAD_GRAYSCALE) < 128
    fmm = fmm_field(blocked, start) if fmm else None
    line = (
        f"{name:<10} {exact.shape[1]}x{exact.shape[0]}  exact {t_exact * 1e3:8.1f} ms"
        f" (cpu {c_exact * 1e3:8.1f} ms)"
    )
    if fmm is not None:
        t_fmm, _, approx = median_time(fmm, repeat)
        both = np.isfinite(exact) & ~np.ma.getmaskarray(approx)
        err = np.abs(np.ma.getdata(approx)[both] - exact[both]) / np.maximum(exact[both], 1.0)
        line += (
            f"  skfmm {t_fmm * 1e3:8.1f} ms  skfmm/exact {t_fmm / t_exact:5.2f}x"
            f"  skfmm error median {np.median(err):.2%} max {err.max():.2%}"
        )
    print(line, flush=True)


def bench_big(repeat: int) -> None:
    """The cluttered map upscaled to 4000 x 4000 (nearest neighbour keeps it binary)."""
    src = cv2.imread(str(MAPS / "cluttered.png"), cv2.IMREAD_GRAYSCALE)
    big = cv2.resize(src, (4000, 4000), interpolation=cv2.INTER_NEAREST)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cluttered4000.png"
        cv2.imwrite(str(path), big)
        t0 = time.perf_counter()
        m = build_map(path)
        t_build = time.perf_counter() - t0
    start = tuple(
        4 * v for v in json.loads((MAPS / "tasks.json").read_text())["cluttered"]["start"]
    )
    init = m.set_init(start)
    t_field, c_field, field = median_time(lambda: distance_field(init), repeat)
    print(
        f"big        4000x4000  exact {t_field:6.2f} s (cpu {c_field:.2f} s; target < 10 s;"
        f" {m.topology.n_cells} cells,"
        f" build {t_build:.1f} s, {np.isfinite(field).mean():.0%} reached)",
        flush=True,
    )


def bench_museum(repeat: int) -> None:
    """The museum's 4000 x 4000 crop round its start, with scikit-fmm, then the whole map."""
    start = tuple(json.loads((MAPS / "tasks.json").read_text())["museum"]["start"])
    src = cv2.imread(str(MAPS / "museum.png"), cv2.IMREAD_UNCHANGED)
    r0 = 2850
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "museum4000.png"
        cv2.imwrite(str(path), src[r0 : r0 + 4000, :4000])
        bench_map("museum4k", path, (start[0], start[1] - r0), repeat)
    bench_map("museum", MAPS / "museum.png", start, repeat, fmm=False)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument(
        "--parts",
        nargs="+",
        choices=PARTS,
        default=list(PARTS),
        help="the 1000 x 1000 maps, the upscaled cluttered map, the museum and its crop",
    )
    args = ap.parse_args()
    tasks = json.loads((MAPS / "tasks.json").read_text())
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"{os.cpu_count()} cpus, load average {load}; median of {args.repeat}", flush=True)
    if "small" in args.parts:
        for name in ("cluttered", "trap", "maze"):
            bench_map(name, MAPS / tasks[name]["image"], tuple(tasks[name]["start"]), args.repeat)
    if "big" in args.parts:
        bench_big(args.repeat)
    if "museum" in args.parts:
        bench_museum(args.repeat)


if __name__ == "__main__":
    main()
