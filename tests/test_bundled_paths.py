"""Every bundled map: 200+ random goals answered exactly and collision-free on the raster.

For each map in maps/tasks.json and the bundled real maps: goals drawn in the raster's free
pixels; on maps small enough for the oracle (fed the raster's free pixels, never the product's
topology), the pixel-exact lengths equal its lengths and the simplified ones are never shorter;
every path starts at the start and ends at the goal, its
segments add up to the reported length, and it crosses no blocked pixel of the source raster.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import oracle
import pytest
import shapely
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
# the brute-force oracle is quadratic in reflex vertices: skip it on pixel-exact free space of
# more vertices than this (about half of them reflex)
ORACLE_MAX_VERTICES = 3000


def random_free(m: cdt_cli.Map, occupied: np.ndarray, n: int, seed: int) -> np.ndarray:
    """Random points of the raster's free pixels (read off the raster, not located by the
    product), in the map's frame."""
    rng = np.random.default_rng(seed)
    rc = np.argwhere(~occupied)
    pick = rc[rng.integers(0, len(rc), n)]
    return m.to_user(pick[:, ::-1] + rng.uniform(0, 1, (n, 2)))


def oracle_polygons(occupied: np.ndarray) -> list | None:
    """The raster's free pixels as the oracle's polygons, or None where the oracle would take
    too long (its cost is quadratic in reflex vertices)."""
    runs = np.count_nonzero(np.diff(np.pad(~occupied, ((0, 0), (1, 1))).astype(np.int8), axis=1))
    if runs > 2 * ORACLE_MAX_VERTICES:
        return None
    free = oracle.pixel_polygons(occupied)
    simple = [shapely.simplify(p, 0) for p in free]
    return free if shapely.get_num_coordinates(simple).sum() <= ORACLE_MAX_VERTICES else None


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
    pts = random_free(m, src.occupied, 201, seed=7)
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
    # the oracle's free space: the raster's free pixels, exactly (``oracle.pixel_polygons``)
    free = oracle_polygons(src.occupied)
    if free is None:
        return
    # pixel-exact, the map's free space is the oracle's: the same lengths; simplified, it is a
    # part of it (conservative): never shorter, and nothing reached that the oracle cannot reach
    exact = cdt_cli.build_map(path, simplify=0).set_init(start).distances(goals)
    local = [tuple(p) for p in m.to_local(goals)]
    want = oracle.shortest_lengths(free, tuple(m.to_local(start)), local) * m.unit
    reach = np.isfinite(want)
    assert np.array_equal(np.isfinite(exact), reach)
    np.testing.assert_allclose(exact[reach], want[reach], rtol=1e-9)
    assert not np.any(np.isfinite(d) & ~reach)
    assert np.all(d[reach & np.isfinite(d)] >= want[reach & np.isfinite(d)] * (1 - 1e-9))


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
