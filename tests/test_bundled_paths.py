"""Every bundled map: 200+ random goals answered exactly and collision-free on the raster.

For each map in maps/tasks.json and the bundled real maps: the lengths equal the oracle's (on
the same conservative polygons), every path starts at the start and ends at the goal, its
segments add up to the reported length, and it crosses no blocked pixel of the source raster.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import oracle
import pytest
from raster_check import path_crosses_blocked

import cdt_cli
from cdt_cli.io.readers import read_source

MAPS = Path(__file__).resolve().parents[1] / "maps"
TASKS = json.loads((MAPS / "tasks.json").read_text())
REAL = [
    "real/turtlebot3_world/turtlebot3_world.yaml",
    "real/nav2_depot/depot.yaml",
    "real/aws_small_house/map.yaml",
    "real/authors_thpp/MESS.png",
]
# the brute-force oracle is quadratic in reflex vertices: skip it above this many
ORACLE_MAX_REFLEX = 1500


def random_free(m: cdt_cli.Map, n: int, seed: int) -> np.ndarray:
    b = np.asarray(m.user_bounds)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(b[:2], b[2:], (n * 200, 2))
    return pts[m.locate(pts) >= 0][:n]


def polygons_of(m: cdt_cli.Map):
    import shapely

    t = m.topology
    polys = []
    for k in range(t.n_components):
        rings = [t.corners[t.ring(j)] for j in np.flatnonzero(t.ring_component == k)]
        shells = [
            r
            for j, r in zip(np.flatnonzero(t.ring_component == k), rings, strict=True)
            if not t.ring_is_hole[j]
        ]
        holes = [
            r
            for j, r in zip(np.flatnonzero(t.ring_component == k), rings, strict=True)
            if t.ring_is_hole[j]
        ]
        polys.append(shapely.Polygon(shells[0], holes))
    return polys


def cases():
    for name, task in TASKS.items():
        yield pytest.param(
            MAPS / task["image"], tuple(task["start"]), [tuple(g) for g in task["goals"]], id=name
        )
    for rel in REAL:
        yield pytest.param(MAPS / rel, None, [], id=rel.split("/")[1])


@pytest.mark.parametrize("path,start,goals", cases())
def test_bundled_map_paths(path, start, goals):
    m = cdt_cli.build_map(path)
    src = read_source(path)
    pts = random_free(m, 201, seed=7)
    if start is None:
        start, pts = tuple(pts[0]), pts[1:]
    goals = np.vstack([np.asarray(goals, dtype=float).reshape(-1, 2), pts])
    assert len(goals) >= 200
    init = m.set_init(start)
    d = init.distances(goals)
    results = init.get_goals(goals)
    for g, r, dist in zip(goals, results, d, strict=True):
        assert r.reachable == np.isfinite(dist)
        if not r.reachable:
            continue
        assert r.length == pytest.approx(dist, rel=1e-12)
        assert r.path[0] == pytest.approx(start, rel=1e-15, abs=1e-15)
        assert np.array_equal(r.path[-1], g)
        seg = np.hypot(*np.diff(r.path, axis=0).T).sum()
        assert seg == pytest.approx(r.length, rel=1e-12)
        # the path is planned in the pixel frame and checked there exactly; the map-frame path
        # is that path converted once
        assert np.array_equal(m.to_user(r.local_path)[:-1], r.path[:-1])
        assert not path_crosses_blocked(src.occupied, r.local_path), (g.tolist(), r.path.tolist())
    if int(m.topology.corner_reflex.sum()) <= ORACLE_MAX_REFLEX:
        local = [tuple(p) for p in m.to_local(goals)]
        want = oracle.shortest_lengths(polygons_of(m), tuple(m.to_local(start)), local)
        want = want * m.unit
        reach = np.isfinite(want)
        assert np.array_equal(np.isfinite(d), reach)
        assert np.all(d[reach] <= want[reach] * (1 + 1e-9))
        np.testing.assert_allclose(d[reach], want[reach], rtol=1e-9)


@pytest.mark.parametrize("name", ["cluttered", "trap"])
def test_large_batches_equal_the_per_goal_answers(name):
    """Batches big enough for the compiled kernel give get_goal's lengths, goal by goal."""
    m = cdt_cli.build_map(MAPS / TASKS[name]["image"])
    init = m.set_init(tuple(TASKS[name]["start"]))
    b = m.topology.bounds
    goals = np.random.default_rng(3).uniform(b[:2], b[2:], (6000, 2))
    goals[:50] = m.topology.corners[:50]  # corners: on walls, cutlines and pinch points
    d = init.distances(goals)
    single = np.array([init.get_goal(g).length for g in goals[::20]])
    assert np.array_equal(d[::20], single)  # bit for bit: one closed form, two compilations
    results = init.get_goals(goals[:5000])
    assert [r.reachable for r in results] == list(np.isfinite(d[:5000]))
