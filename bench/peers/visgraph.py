"""extremitypathfinder (visibility graph over extremities) on cdt's polygons.

The environment is the free-space component holding the start: its exterior ring and hole
rings taken from ``m.topology`` (exterior counter-clockwise, holes clockwise: the orientation
the library asks for). Pinch points appear twice in cdt's rings; they are kept as they are.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import shapely
import shapely.prepared

TOLERANCE = 1e-7  # paths along walls touch the boundary; accept that much rounding


def rings_of_component(topology, component: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """(exterior, holes) coordinates of one connected component of the free space."""
    exterior, holes = None, []
    for j in range(len(topology.ring_ptr) - 1):
        if topology.ring_component[j] != component:
            continue
        xy = topology.corners[topology.ring(j)]
        if topology.ring_is_hole[j]:
            holes.append(xy)
        else:
            exterior = xy
    return exterior, holes


def run(topology, component: int, start, goals) -> dict:
    """Preparation time, per-query times, lengths (nan when it finds none) and whether each
    path stays in the free space (a known weakness of the library, so it is checked)."""
    from extremitypathfinder import PolygonEnvironment

    exterior, holes = rings_of_component(topology, component)
    env = PolygonEnvironment()
    t0 = time.perf_counter()
    env.store(
        [tuple(p) for p in exterior], [[tuple(p) for p in h] for h in holes], validate=False
    )  # store() also prepares the visibility graph
    t_prep = time.perf_counter() - t0
    times, lengths, valid = [], [], []
    free = shapely.prepared.prep(shapely.Polygon(exterior, holes).buffer(TOLERANCE))
    for g in goals:
        t = time.perf_counter()
        path, length = env.find_shortest_path(tuple(start), tuple(g), verify=False)
        times.append(time.perf_counter() - t)
        lengths.append(np.nan if length is None else float(length))
        valid.append(length is not None and free.covers(shapely.LineString(path)))
    return {
        "t_prep": t_prep,
        "t_query": statistics.median(times),
        "t_query_min": min(times),
        "t_query_max": max(times),
        "lengths": np.array(lengths),
        "valid": np.array(valid),
    }
