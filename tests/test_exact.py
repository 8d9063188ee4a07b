"""Exactness of SetInit + GetGoal against independent references.

- random polygon maps (hypothesis) against the brute-force visibility-graph oracle;
- pixel-exact MovingAI grids against Polyanya's optimal lengths, every scenario line;
- every returned path: starts at the start, ends at the goal, its segments add up to the
  reported length, it stays in the free space and crosses no blocked pixel of the raster.
"""

from __future__ import annotations

import json
from collections import defaultdict

import numpy as np
import oracle
import pytest
import shapely
from data_paths import data_file
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from movingai_scen import load_cases
from raster_check import path_crosses_blocked
from strategies import free_points, occupancy_grids, polygon_maps

from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import dissect

REL = 1e-9


def check_against_oracle(polys, bounds, start, goals, **dissect_options) -> None:
    m = Map(topology=dissect(polys, bounds, **dissect_options), frame=Frame.identity("geojson"))
    init = m.set_init(start)
    want = oracle.shortest_lengths(polys, start, goals)
    got = init.distances(np.asarray(goals, dtype=float))
    for g, w, d in zip(goals, want, got, strict=True):
        r = init.get_goal(g)
        assert r.length == pytest.approx(d, rel=1e-12) or (np.isinf(d) and not r.reachable)
        if np.isinf(w):
            # the oracle's exact predicates put a point a rounding error outside the free space
            # out of it; the product counts points within 1e-9 of a cell as inside
            near = min(shapely.distance(p, shapely.Point(g)) for p in polys) < 1e-9
            assert np.isinf(d) or near, f"goal {g} unreachable for the oracle, product says {d}"
            continue
        assert d <= w * (1 + REL) + 1e-12, f"goal {g}: product {d} longer than oracle {w}"
        assert r.path[0].tolist() == list(start) and r.path[-1].tolist() == list(g)
        assert np.hypot(*np.diff(r.path, axis=0).T).sum() == pytest.approx(d, rel=1e-12, abs=1e-12)
        if d < w * (1 - REL):  # shorter than the oracle: only right if the path is valid
            assert oracle.path_is_valid(polys, [tuple(p) for p in r.path]), (g, d, w)


# Valid maps the random polygon maps below found to break the dissection: a hole vertex a
# rounding error from the shell's edge, vertices 1e-16 off the line through their neighbours
# and repeated to the last bit (now decided exactly: turns, touches, triangle orientation).
ROUNDING_MAPS = [
    (
        "POLYGON ((0 0, 0 16, 16 16, 16 0, 4.166666666666667 0, 5.785714285714286 "
        "0.5714285714285714, 3.1203703703703702 0.0555555555555556, 3.083333333333333 0, "
        "0 0), (5 1, 3.9565217391304346 0.2173913043478261, 8 1, 5 1))"
    ),
    (
        "POLYGON ((0 0, 0 16, 16 16, 16 0, 4.222222222222221 0, 4.31578947368421 "
        "0.0526315789473682, 5.785714285714286 0.5714285714285714, 4.950819672131147 "
        "0.4098360655737704, 4.950819672131147 0.4098360655737705, 3.2683802032642353 "
        "0.0842026199866262, 3.1203703703703702 0.0555555555555556, 3.1203703703703702 "
        "0.0555555555555555, 3.081730769230769 0.0480769230769231, 3.0416666666666665 0, "
        "0 0))"
    ),
]


@pytest.mark.parametrize("wkt", ROUNDING_MAPS)
def test_maps_with_vertices_a_rounding_error_apart_match_the_oracle(wkt):
    poly = shapely.from_wkt(wkt)
    assert poly.is_valid
    check_against_oracle([poly], (0.0, 0.0, 16.0, 16.0), (0.0, 0.0), [(8.0, 8.0), (5.0, 0.9)])


def test_a_start_and_a_goal_a_rounding_beside_one_cutline_are_joined_straight():
    """(3.005, 0.4995) and (6.333333333333334, 1/6) lie a rounding to either side of the cutline
    from the hole's corner (3, 0.5) to (8, 0): the straight segment between them runs along
    it. Where that segment meets the cutline's line was computed as the intersection of two
    lines nearly parallel, which is noise: it fell beyond the corner, and the path was bent
    round it (3.35498 against 3.34493), by SetInit and by the search alike."""
    polys = [
        shapely.Polygon(
            [(0, 0), (0, 8), (8, 8), (8, 0)], [[(3, 1.5), (1, 1.5), (1, 0.5), (3, 0.5)]]
        )
    ]
    start, goals = (3.005, 0.4995), [(6.333333333333334, 1 / 6), (5.5, 0.25), (8.0, 0.0)]
    for chain in (None, 8):
        check_against_oracle(polys, (0, 0, 8, 8), start, goals, fan_chain=chain)
    m = Map(topology=dissect(polys, (0, 0, 8, 8)), frame=Frame.identity("geojson"))
    init = m.set_init(start)
    for g in goals:
        assert m.path(start, g).length == init.get_goal(g).length
        assert len(init.get_goal(g).path) == 2  # straight


@pytest.mark.parametrize("row", range(5))
def test_starts_and_goals_beside_cutlines_a_fuzz_run_found_answered_long(row):
    """Random polygon and fan maps with a start and a goal drawn on or a rounding beside
    cutlines (``tests/data/cutline_cases.jsonl``), answered 0.2 % to 28.6 % long by SetInit and
    the search alike until the closed form stopped intersecting nearly parallel lines."""
    d = json.loads(data_file("cutline_cases.jsonl").read_text().splitlines()[row])
    polys, bounds = [shapely.from_wkt(w) for w in d["polys"]], tuple(d["bounds"])
    start, goal = tuple(d["start"]), tuple(d["goal"])
    check_against_oracle(polys, bounds, start, [goal], fan_chain=d["chain"])
    m = Map(topology=dissect(polys, bounds, fan_chain=d["chain"]), frame=Frame.identity("geojson"))
    want = m.set_init(start).get_goal(goal).length
    assert m.path(start, goal).length == pytest.approx(want, rel=1e-12)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_polygon_maps_match_the_oracle(data):
    polys, bounds = data.draw(polygon_maps())
    start = data.draw(free_points(polys))
    goals = [data.draw(free_points(polys)) for _ in range(data.draw(st.integers(1, 6)))]
    check_against_oracle(polys, bounds, start, goals)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grid=occupancy_grids(), data=st.data())
def test_random_grids_pixel_exact_match_the_oracle_and_stay_off_blocked_pixels(grid, data):
    polys = free_space_from_mask(grid, simplify=0)
    if not polys:
        return
    h, w = grid.shape
    corners = [(x, y) for x in range(w + 1) for y in range(h + 1)]
    pts = data.draw(st.lists(st.sampled_from(corners), min_size=2, max_size=6))
    free = [p for p in pts if any(q.covers(shapely.Point(p)) for q in polys)]
    if len(free) < 2:
        return
    start, goals = free[0], free[1:]
    check_against_oracle(polys, (0, 0, w, h), start, goals)
    m = Map(topology=dissect(polys, (0, 0, w, h)), frame=Frame.identity())
    init = m.set_init(start)
    for r in init.get_goals(goals):
        if r.reachable:
            assert not path_crosses_blocked(grid, r.path), (start, r.goal, r.path.tolist())


POLYANYA_MAPS = [
    "dao/den403d",
    "dao/lak519d",
    "dao/brc000d",
    "da2/ht_store",
    "da2/lt_gallowsprison_n",
    "da2/ht_keep",
    "dao/orz303d",
]


@pytest.mark.parametrize("name", POLYANYA_MAPS)
def test_polyanya_lengths_on_every_scenario_line(name):
    occupied, cases = load_cases(data_file(f"movingai-polyanya/{name}.map"))
    polys = free_space_from_mask(occupied, simplify=0)
    h, w = occupied.shape
    m = Map(topology=dissect(polys, (0, 0, w, h)), frame=Frame.identity())
    by_start = defaultdict(list)
    for s, g, length in cases:
        by_start[s].append((g, length))
    checked = 0
    for s, rows in by_start.items():
        init = m.set_init(s)
        goals = np.array([g for g, _ in rows], dtype=float)
        got = init.distances(goals)
        want = np.array([length for _, length in rows])
        reach = np.isfinite(want)
        assert np.array_equal(np.isfinite(got), reach), s
        np.testing.assert_allclose(got[reach], want[reach], rtol=1e-6)
        for r in init.get_goals(goals[reach][:3]):
            assert not path_crosses_blocked(occupied, r.path)
        checked += len(rows)
    assert checked == len(cases) > 0
