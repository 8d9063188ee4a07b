"""Profile tracing and simplification on random speckle (a noisy SLAM map's stand-in).

    python bench/profile_speckle.py N [--density 0.3] [--seed 0] [--cprofile]

Run one process per N: peak RSS (ru_maxrss) is per process and only grows, so the figure after
each stage is the peak so far. Prints one JSON line: wall and CPU seconds, peak RSS (MB) and
vertex counts per stage. The blocked mask is ``default_rng(seed).random((N, N)) < density``.
"""

from __future__ import annotations

import argparse
import json
import resource
import time

import numpy as np
import shapely

from cdt_cli.geometry import polygons


def peak_rss_mb() -> int:
    return round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)


def n_vertices(polys: np.ndarray) -> int:
    return int(
        np.sum(shapely.get_num_coordinates(polys))
        - np.sum(1 + shapely.get_num_interior_rings(polys))
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", type=int)
    ap.add_argument("--density", type=float, default=0.3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cprofile", action="store_true", help="print the top functions too")
    args = ap.parse_args()
    blocked = np.random.default_rng(args.seed).random((args.n, args.n)) < args.density
    row = {"n": args.n, "start_rss_mb": peak_rss_mb()}
    if args.cprofile:
        import cProfile

        prof = cProfile.Profile(timer=time.process_time)
        prof.enable()

    wall, cpu = time.perf_counter(), time.process_time()
    rings = polygons._exact_rings(~blocked)
    row["trace_s"] = round(time.perf_counter() - wall, 3)
    row["trace_cpu_s"] = round(time.process_time() - cpu, 3)
    row["trace_rss_mb"] = peak_rss_mb()
    coords, ring_off, poly_off = rings
    row["polygons"], row["rings"] = len(poly_off) - 1, len(ring_off) - 1
    row["trace_vertices"] = len(coords) - row["rings"]

    wall, cpu = time.perf_counter(), time.process_time()
    tol = 1.0 + polygons.STAIRCASE_SLACK  # the default --simplify 1
    out = shapely.orient_polygons(polygons._mask_polygons(rings, tol, lambda _msg: None))
    row["simplify_s"] = round(time.perf_counter() - wall, 3)
    row["simplify_cpu_s"] = round(time.process_time() - cpu, 3)
    row["simplify_rss_mb"] = peak_rss_mb()
    row["simplify_vertices"] = n_vertices(out)

    if args.cprofile:
        import pstats

        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
