"""Cells, cutlines and time of both dissection methods on synthetic and real maps.

Run from the repo root: ``python bench/bench_dissection.py [--repeat 5] [--big]``. Prints a
markdown table (median time of ``--repeat`` runs, after one warm-up run that also compiles).
``--big`` adds a 9728 x 9728 synthetic building (the scale of the Deutsches Museum map).
"""

from __future__ import annotations

import argparse
import statistics
import time
from functools import partial
from pathlib import Path

import numpy as np
import shapely

from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.io.readers import read_source
from cdt_cli.mesh.dissection import METHODS, dissect

MAPS = Path(__file__).resolve().parents[1].parent / "shared" / "maps"
REAL = [
    "real/ros/turtlebot3/noetic_turtlebot3_navigation/map.yaml",
    "real/ros/nav2_bringup/warehouse.yaml",
    "real/ros/nav2_bringup/depot.yaml",
    "real/ros/ogm2pgbm/museum.yaml",
    "real/ros/willow_garage/willow-full.pgm",
    "real/ros/willow_garage/willow-full-0.05.pgm",
    "real/movingai/bgmaps/AR0500SR.map",
    "real/movingai/dao/den501d.map",
    "real/movingai/mazes/maze512-1-0.map",
    "real/movingai/street/Milan_1_1024.map",
    "authors/THPP/MAZE.png",
    "authors/THPP/realmap.png",
]


def random_boxes(size: int, n: int, seed: int) -> np.ndarray:
    """Occupancy mask of ``n`` random rectangles (overlapping, touching) in a walled square."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((size, size), dtype=bool)
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    for x, y, w, h in zip(
        *rng.integers(0, size, (2, n)), *rng.integers(2, size // 20, (2, n)), strict=True
    ):
        occ[y : y + h, x : x + w] = True
    return occ


def building(size: int, room: int, seed: int) -> np.ndarray:
    """Rooms on a grid with door gaps and furniture blocks: a large indoor map."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((size, size), dtype=bool)
    wall = 6
    for k in range(0, size, room):
        occ[k : k + wall, :] = True
        occ[:, k : k + wall] = True
    for k in range(0, size, room):
        for j in range(0, size, room):
            for dx, dy in ((room // 3, 0), (0, room // 3)):
                occ[
                    k + dy : k + dy + wall + (30 if dy else 0),
                    j + dx : j + dx + wall + (30 if dx else 0),
                ] = False
            for _ in range(3):
                x, y = rng.integers(j + 20, j + room - 40), rng.integers(k + 20, k + room - 40)
                occ[y : y + rng.integers(5, 30), x : x + rng.integers(5, 30)] = True
    occ[[0, -1], :] = occ[:, [0, -1]] = True
    return occ


def cases(big: bool):
    yield "synthetic 1000x1000, 300 boxes", random_boxes(1000, 300, 1)
    yield "synthetic 2000x2000, 1500 boxes", random_boxes(2000, 1500, 2)
    yield "synthetic building 2432x2432", building(2432, 152, 3)
    if big:
        yield "synthetic building 9728x9728", building(9728, 152, 4)
    for name in REAL:
        path = MAPS / name
        if path.exists():
            yield name, read_source(path, frame="pixel").occupied


def median_time(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--big", action="store_true")
    ap.add_argument(
        "--only",
        default="",
        help="run only maps whose name contains one of these (comma-separated)",
    )
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument(
        "--authors-max-vertices",
        type=int,
        default=6000,
        help="skip the (quadratic) authors' method above this many vertices",
    )
    args = ap.parse_args()
    methods = args.methods.split(",")
    head = "| map | W x H | vertices | reflex |" + "".join(
        f" {m} cells | {m} cutlines | {m} ms |" for m in methods
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for name, occ in cases(args.big):
        if args.only and not any(part in name for part in args.only.split(",")):
            continue
        polys = free_space_from_mask(occ, simplify=1.0)
        if not polys:  # 1-pixel corridors vanish at simplify 1 (it erodes by half a pixel)
            polys = free_space_from_mask(occ, simplify=0.0)
            name += " (simplify 0)"
        bounds = (0.0, 0.0, float(occ.shape[1]), float(occ.shape[0]))
        row = f"| {name} | {occ.shape[1]} x {occ.shape[0]} |"
        n_vertices = int(shapely.get_num_coordinates(shapely.get_rings(polys)).sum())
        n_vertices -= len(shapely.get_rings(polys))  # closing points
        row += f" {n_vertices} |"
        first = True
        for method in methods:
            if method == "authors" and n_vertices > args.authors_max_vertices:
                row += " - | - | - |"
                continue
            t = dissect(polys, bounds, method)
            if first:
                row += f" {int(t.corner_reflex.sum())} |"
                first = False
            ms = 1e3 * median_time(partial(dissect, polys, bounds, method), args.repeat)
            row += f" {t.n_cells} | {t.n_cutlines} | {ms:.1f} |"
        print(row, flush=True)


if __name__ == "__main__":
    main()
