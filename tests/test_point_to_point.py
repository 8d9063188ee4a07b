"""The point-to-point search against a whole SetInit, Polyanya's lengths and the oracle.

- every MovingAI scenario line: the search's length equals Polyanya's (to its printed digits)
  and, on a sample (on two maps every line), get_goal's from a full SetInit bit for bit, with
  the same path, which stays off the blocked pixels and adds up to its length;
- random polygon maps and grids (hypothesis): starts and goals inside, on edges, on vertices
  (cutline ends, pinches), in other components: the same answers as SetInit + GetGoal (the
  length bit for bit, the path unless another is exactly as short) and the independent
  oracle's lengths;
- ``cdt path`` writes the very bytes ``cdt get-goal`` writes from a SetInit, and
  ``Map.paths`` equals ``Map.path`` pair by pair.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import oracle
import pytest
import shapely
from cli_run import run_cli
from data_paths import data_file
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from movingai_scen import load_cases
from raster_check import path_crosses_blocked
from result_check import FRAMES, as_given, goal_points, outcome, same
from strategies import cutline_points, fan_maps, free_points, occupancy_grids, polygon_maps

from cdt_cli.api import Map, build_map
from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import dissect
from cdt_cli.planning._point_to_point import STATUSES, bridge_blocks
from cdt_cli.planning.result import FOUND, GOAL_NOT_FREE, START_NOT_FREE, UNREACHABLE, GoalResult
from cdt_cli.planning.setinit import CellGraph

ROOT = Path(__file__).resolve().parents[1]
SCENARIO_MAPS = ["dao/den403d", "dao/lak519d", "da2/ht_store", "da2/lt_gallowsprison_n"]


def grid_map(occupied: np.ndarray) -> Map:
    h, w = occupied.shape
    polys = free_space_from_mask(occupied, simplify=0)
    return Map(topology=dissect(polys, (0, 0, w, h)), frame=Frame.identity())


def check_like_setinit(
    m: Map, start, goals, *, same_path: bool = True, same_bits: bool = True
) -> None:
    """The search answers each goal as SetInit + GetGoal does: reachability and the length bit
    for bit (to 1e-12 relative unless ``same_bits``), the same waypoints (unless ``same_path``
    is off), and a path from the start to the goal whose segments add up to it. Random maps
    turn ``same_path`` off: there two different paths can be exactly as short (round either
    side of a square met corner to corner), and which one each takes is a tie."""
    init = m.set_init(start)
    for r in init.get_goals(goals):
        got = m.path(start, r.goal)
        assert got.reachable == r.reachable, (start, r.goal)
        assert (got.error is None) == (r.error is None)
        if not r.reachable:
            assert got.path is None
            continue
        if same_bits:
            assert got.length == r.length, (start, r.goal)  # the same bits, so the same bytes
        assert got.length == pytest.approx(r.length, rel=1e-12), (start, r.goal)
        assert not same_path or np.array_equal(got.path, r.path), (start, r.goal)
        assert got.path[0].tolist() == list(start) and got.path[-1].tolist() == list(r.goal)
        seg = np.hypot(*np.diff(got.path, axis=0).T).sum()
        assert seg == pytest.approx(got.length, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", SCENARIO_MAPS)
def test_every_scenario_line_has_polyanyas_length(name):
    occupied, cases = load_cases(data_file(f"movingai-polyanya/{name}.map"))
    m = grid_map(occupied)
    p2p = m.point_to_point
    for s, g, want in cases:
        status, got = p2p.length(s, g)
        if np.isinf(want):
            assert status == UNREACHABLE, (s, g)
        else:
            assert status == FOUND and got == pytest.approx(want, rel=1e-6), (s, g, got, want)
    # a sample (the longest buckets last) against a whole SetInit, paths off blocked pixels
    for s, g, _ in cases[-15:]:
        check_like_setinit(m, s, [g])
        r = m.path(s, g)
        if r.reachable:
            assert not path_crosses_blocked(occupied, r.path)


@pytest.mark.parametrize("name", ["dao/lak519d", "dao/brc000d"])
def test_every_scenario_line_bit_for_bit_like_setinit(name):
    # paths along wall lines pass corners that a drawn path drops; summed through them or
    # straight past them a length rounds differently, and the search and SetInit reach such
    # corners in different orders (on these maps that put lines an ulp apart)
    occupied, cases = load_cases(data_file(f"movingai-polyanya/{name}.map"))
    m = grid_map(occupied)
    by_start: dict[tuple, list] = {}
    for s, g, _ in cases:
        by_start.setdefault(tuple(s), []).append(tuple(g))
    for s, goals in by_start.items():
        check_like_setinit(m, s, goals)


def bridge_points(topo) -> list[tuple[float, float]]:
    """The ends and midpoints of the cell graph's bridges: starts and goals whose cells lie in
    two blocks (the route is then no chain), and corners a route's roots share with the
    bridge they leave a block by."""
    graph = CellGraph.build(topo)
    block = bridge_blocks(graph.edge_ptr, graph.edge_cut, graph.edge_other)[0]
    cells = np.asarray(topo.cutline_cells).reshape(-1, 2)
    ends = topo.corners[np.asarray(topo.cutlines)]
    pts = []
    for c in np.flatnonzero(block[cells[:, 0]] != block[cells[:, 1]]):
        a, b = ends[c]
        pts += [tuple(a), tuple(b), tuple((a + b) / 2)]
    return [(float(x), float(y)) for x, y in pts]


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_starts_and_goals_on_bridges_like_setinit(data):
    # the root keys count the bridges still to cross when the route is one chain of blocks;
    # on a bridge (its ends, its middle) the start or goal lies in two blocks and they do not
    occupied, cases = load_cases(data_file("movingai-polyanya/dao/den403d.map"))
    m = grid_map(occupied)
    on_bridges = bridge_points(m.topology)
    scenario = [p for s, g, _ in cases for p in (tuple(s), tuple(g))]
    points = st.sampled_from(on_bridges) | st.sampled_from(scenario)
    start = data.draw(points)
    goals = data.draw(st.lists(points, min_size=20, max_size=40))
    # same_path off: random pairs meet exact ties, from (71, 5) to (51, 41) by (64, 8) and then
    # (60, 36) or (55, 13) (sqrt(800) + sqrt(106) both ways); the length is the same bits
    check_like_setinit(m, start, goals, same_path=False)


def check_against_oracle(polys, bounds, start, goals, *, landmarks: int = 0) -> None:
    """``check_like_setinit`` and the oracle's lengths, the search given ``landmarks``
    landmarks read from a query's first settled root on (tests/test_landmarks.py)."""
    try:
        topo = dissect(polys, bounds)
    except RuntimeError:
        # the dissection's own failures ("a cell at a pinch point fits no wedge", "triangulation
        # walls do not match": holes touching at a pinch) are not the search's
        assume(False)
    m = Map(topology=topo, frame=Frame.identity("geojson"))
    if landmarks:
        m.use_landmarks(landmarks, after=1)
    check_like_setinit(m, start, goals, same_path=False)
    want = oracle.shortest_lengths(polys, start, goals)
    for g, w in zip(goals, want, strict=True):
        r = m.path(start, g)
        if np.isinf(w):
            # the oracle puts a point a rounding error outside the free space out of it
            near = min(shapely.distance(p, shapely.Point(g)) for p in polys) < 1e-9
            assert not r.reachable or near, (start, g, r.length)
            continue
        assert r.reachable, (start, g, w)
        assert r.length <= w * (1 + 1e-9) + 1e-12, (start, g, r.length, w)
        if r.length < w * (1 - 1e-9):
            assert oracle.path_is_valid(polys, [tuple(p) for p in r.path]), (g, r.length, w)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_polygon_maps_like_setinit_and_the_oracle(data):
    # obstacles may touch at corners (pinches) and split the free space into components
    polys, bounds = data.draw(polygon_maps())
    start = data.draw(free_points(polys))
    goals = [data.draw(free_points(polys)) for _ in range(data.draw(st.integers(1, 5)))]
    check_against_oracle(polys, bounds, start, goals)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_starts_and_goals_on_or_beside_cutlines_like_setinit_and_the_oracle(data):
    # a start on a cutline or a rounding beside it (near its ends too) sees through it almost
    # half a turn: the cone the search shares with SetInit was once taken the wrong way round;
    # a start and a goal beside one cutline are joined along it, and where that segment met
    # the cutline's line was once noise
    polys, bounds = data.draw(fan_maps() | polygon_maps(max_obstacles=4))
    chain = data.draw(st.sampled_from([None, 8]))
    try:
        topo = dissect(polys, bounds, fan_chain=chain)
    except RuntimeError:  # the dissection's own failures at pinches (see check_against_oracle)
        assume(False)
    assume(len(topo.cutlines) > 0)
    m = Map(topology=topo, frame=Frame.identity("geojson"))

    def on_cutline():
        p = data.draw(cutline_points(topo))
        return p if any(q.covers(shapely.Point(p)) for q in polys) else None

    start = on_cutline()
    assume(start is not None)
    goals = [
        (on_cutline() if data.draw(st.booleans()) else None) or data.draw(free_points(polys))
        for _ in range(6)
    ]
    # same_bits off too: a goal a rounding beside the ray from the start past a corner is
    # reached straight by one and round the corner by the other, an ulp apart (start
    # (36.65625, 0.34375), goal (34.083333333333336, 2.9166666666666665), corner (34.25, 2.75)
    # 5e-15 off that segment; found at 5x this test's examples, before and after
    # tests/test_shadow_rays.py's fixes)
    check_like_setinit(m, start, goals, same_path=False, same_bits=False)
    for g, w in zip(goals, oracle.shortest_lengths(polys, start, goals), strict=True):
        r = m.path(start, g)
        assert r.reachable == np.isfinite(w), (start, g, r.length, w)
        assert not r.reachable or r.length <= w * (1 + 1e-9) + 1e-12, (start, g, r.length, w)


@pytest.mark.parametrize("landmarks", [0, 2])
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grid=occupancy_grids(), data=st.data())
def test_random_grids_on_pixel_corners_like_setinit(landmarks, grid, data):
    # pixel corners: cutline ends, reflex corners and the pinches of diagonal touches; with
    # landmarks (tests/test_landmarks.py) read from the first settled root on too
    polys = free_space_from_mask(grid, simplify=0)
    if not polys:
        return
    h, w = grid.shape
    corners = [(float(x), float(y)) for x in range(w + 1) for y in range(h + 1)]
    pts = data.draw(st.lists(st.sampled_from(corners), min_size=2, max_size=6))
    free = [p for p in pts if any(q.covers(shapely.Point(p)) for q in polys)]
    if len(free) < 2:
        return
    m = Map(topology=dissect(polys, (0, 0, w, h)), frame=Frame.identity())
    if landmarks:
        m.use_landmarks(landmarks, after=1)
    # same_bits off: GetGoal's closed form can put an entry inside J that rounds onto J's end,
    # then sums the path as bending there, where the search reaches the goal straight past the
    # corner: 14.848320567058453 against ...455, from (10, 0) to (8, 14) past (9, 9) (found at
    # 10x this test's examples, with and without landmarks; scenario lines stay bit for bit)
    check_like_setinit(m, free[0], free[1:], same_path=False, same_bits=False)
    for r in m.path_results(free[0], free[1:]):
        if r.reachable:
            assert not path_crosses_blocked(grid, r.path)


def test_the_compiled_search_codes_its_outcomes_as_python_names_them():
    # the search's cdef enum and planning/result.py's constants are two definitions of one code
    assert STATUSES == (FOUND, UNREACHABLE, START_NOT_FREE, GOAL_NOT_FREE)


def test_goal_in_another_component_is_unreachable_without_a_search():
    occupied = np.zeros((20, 40), bool)
    occupied[:, 19:21] = True  # a wall from top to bottom: two components
    m = grid_map(occupied)
    p2p = m.point_to_point
    assert p2p.query((2.0, 2.0), (35.0, 15.0)).status == UNREACHABLE
    assert p2p.search.settled == 0  # answered from the components, before any search
    assert p2p.query((2.0, 2.0), (15.0, 15.0)).status == FOUND
    assert not m.path((2.0, 2.0), (35.0, 15.0)).reachable


def test_map_paths_equal_map_path_pair_by_pair():
    occupied, cases = load_cases(data_file("movingai-polyanya/da2/ht_store.map"))
    m = grid_map(occupied)
    cases = cases[-30:] + [(cases[0][0], (0.0, 0.0), np.inf)]  # the last goal is blocked
    starts = np.array([s for s, _, _ in cases])
    goals = np.array([g for _, g, _ in cases])
    out = m.paths(starts, goals)
    assert out.length.shape == out.status.shape == (len(cases),)
    for i, (s, g) in enumerate(zip(starts.tolist(), goals.tolist(), strict=True)):
        r = m.path(s, g)
        assert bool(out.reachable[i]) == r.reachable
        if r.reachable:
            assert out.length[i] == r.length
            assert np.array_equal(out.path(i), r.path)
        else:
            assert out.path(i) is None and np.isinf(out.length[i])
    assert out.status[-1] == 3  # goal not free


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_compiled_path_answers_as_the_checked_one(data):
    """``Map.path``'s common case runs in one compiled call (``Search.path_result``); every
    other pair goes through ``Map._path_checked``. On random maps in several frames, with
    points on corners, cutlines and cell edges, in obstacles, outside, not finite, given as
    tuples, lists, numpy floats, ints or not as two numbers: the same ``GoalResult`` bit for
    bit, or the same error."""
    polys, bounds = data.draw(polygon_maps(max_obstacles=5))
    m = Map(topology=dissect(polys, bounds), frame=data.draw(st.sampled_from(FRAMES)))
    local = [data.draw(goal_points(m, polys)) for _ in range(data.draw(st.integers(2, 8)))]
    user = [tuple(float(v) for v in m.to_user(np.asarray(p, np.float64))) for p in local]
    user += [(math.nan, 1.0), (1e300, -1e300)]
    for _ in range(8):
        start = as_given(data.draw, *data.draw(st.sampled_from(user)))
        goal = as_given(data.draw, *data.draw(st.sampled_from(user)))
        snap = data.draw(st.booleans())
        want = outcome(m._path_checked, start, goal, snap=snap)
        assert _same_outcome(outcome(m.path, start, goal, snap=snap), want)
        if not snap:
            r = m.point_to_point.answer(start, goal)
            event("compiled" if r is not None else "checked")
            assert r is None or (isinstance(want, GoalResult) and _same_outcome(r, want))


def _same_outcome(got, want) -> bool:
    """``same`` for results; equal error types and messages otherwise."""
    if isinstance(want, GoalResult):
        same(got, want)
        return True
    return got == want


def walled_or_ros(which: str, count: int) -> tuple[Map, np.ndarray]:
    """A grid split by a wall from top to bottom (two components), or a ROS map in metres,
    and ``count`` random points over its bounds."""
    if which == "walled":
        occupied = np.zeros((20, 40), bool)
        occupied[:, 19:21] = True
        m, lo, hi, seed = grid_map(occupied), (0, 0), (40, 20), 5
    else:
        m = build_map(ROOT / "maps" / "real" / "turtlebot3_world" / "turtlebot3_world.yaml")
        x0, y0, x1, y1 = m.user_bounds
        lo, hi, seed = (x0, y0), (x1, y1), 7
    return m, np.random.default_rng(seed).uniform(lo, hi, size=(count, 2))


@pytest.mark.parametrize("which", ["walled", "ros"])
def test_the_compiled_path_answers_unreachable_and_world_frames_as_the_checked_one(which):
    """Two components (a goal no path reaches, answered compiled) and a ROS map in metres
    (a y flip, every conversion rounds): ``Map.path`` equals ``Map._path_checked`` bit for bit
    on every pair, compiled where both points are free."""
    m, pts = walled_or_ros(which, 24)
    pts = [tuple(p) for p in pts.tolist()]
    kinds = set()
    for start in pts:
        for goal in pts:
            want = outcome(m._path_checked, start, goal, snap=False)
            assert _same_outcome(outcome(m.path, start, goal, snap=False), want)
            r = m.point_to_point.answer(start, goal)
            if r is not None:
                assert _same_outcome(r, want)
                kinds.add("found" if r.reachable else "unreachable")
            else:
                kinds.add("checked")
    assert kinds == (
        {"found", "unreachable", "checked"} if which == "walled" else {"found", "checked"}
    )


@pytest.mark.parametrize("which", ["grid", "walled", "ros"])
def test_map_lengths_equal_map_paths(which):
    """``Map.lengths`` and ``Map.paths`` run the searches in one compiled loop; their lengths
    and statuses are equal bit for bit, and each row of ``Map.paths`` is ``Map.path``'s, in
    the map's own frame and units (a ROS map in metres), with starts and goals in obstacles,
    outside the map, not finite, and in another component."""
    if which == "grid":
        occupied, cases = load_cases(data_file("movingai-polyanya/da2/ht_store.map"))
        m = grid_map(occupied)
        pts = np.array([p for s, g, _ in cases[-40:] for p in (s, g)])
    elif which == "walled":
        m, pts = walled_or_ros(which, 60)
    else:
        m, pts = walled_or_ros(which, 4000)
        free = m.locate(pts) >= 0
        pts = np.vstack([pts[free][:60], pts[~free][:20]])  # mostly free, some blocked
    pts = np.vstack([pts, [[-1e6, 0.0], [np.nan, 1.0]]])
    rng = np.random.default_rng(3)
    starts, goals = pts[rng.permutation(len(pts))], pts[rng.permutation(len(pts))]
    length, status = m.lengths(starts, goals)
    want = m.paths(starts, goals)
    assert np.array_equal(status, want.status)
    assert np.array_equal(length, want.length)
    for i, (s, g) in enumerate(zip(starts.tolist(), goals.tolist(), strict=True)):
        one = outcome(m.path, s, g, snap=False)  # Map.paths' rows are Map.path's, bit for bit
        if not isinstance(one, GoalResult):  # a start not free, a goal not a finite point
            which = START_NOT_FREE if one[1].startswith("start") else GOAL_NOT_FREE
            assert status[i] == which and want.path(i) is None
            continue
        assert (bool(want.reachable[i]), want.length[i]) == (one.reachable, one.length)
        p = want.path(i)
        assert (p is None) == (one.path is None)
        assert p is None or (p.shape == one.path.shape and p.tobytes() == one.path.tobytes())
    assert set(status.tolist()) >= ({0, 1, 2, 3} if which == "walled" else {0, 2, 3})
    with pytest.raises(CdtError, match="pairs need one of each"):
        m.lengths(starts, goals[:-1])


def test_cdt_path_writes_the_bytes_get_goal_writes(tmp_path):
    src = data_file("movingai-polyanya/da2/ht_store.map")
    _, cases = load_cases(src)
    built, init = tmp_path / "m.cdtmap", tmp_path / "m.cdtinit"
    build_map(src, simplify=0).save(built)
    start = cases[-1][0]
    goals = [g for s, g, _ in cases if s == start] + [g for _, g, _ in cases[-12:]]
    goal_args = [a for g in goals for a in ("--goal", str(g[0]), str(g[1]))]
    goal_args += ["--goal", "0", "0"]  # in an obstacle: the same message and exit code
    code, _, _ = run_cli("set-init", built, "--start", *map(str, start), "-o", init, "-q")
    assert code == 0
    for fmt in ("jsonl", "csv", "text"):
        want = run_cli("get-goal", init, *goal_args, "--format", fmt)
        got = run_cli("path", built, "--start", *map(str, start), *goal_args, "--format", fmt)
        assert got == want, fmt
        assert got[0] == 4
    lines = [
        json.loads(x)
        for x in run_cli(
            "path", built, "--start", *map(str, start), *goal_args, "--format", "jsonl"
        )[1].splitlines()
    ]
    assert sum(x["reachable"] for x in lines) == len(goals)


def test_cdt_path_refuses_a_start_in_an_obstacle(tmp_path):
    src = data_file("movingai-polyanya/da2/ht_store.map")
    built = tmp_path / "m.cdtmap"
    build_map(src, simplify=0).save(built)
    code, out, err = run_cli("path", built, "--start", "0", "0", "--goal", "5", "5")
    assert code == 2 and out == ""
    assert err.strip().splitlines()[-1].startswith("cdt: error: start (0, 0) is")


def test_plan_with_one_goal_and_no_cached_init_searches_point_to_point(tmp_path):
    src = data_file("movingai-polyanya/da2/ht_store.map")
    _, cases = load_cases(src)
    (s, g, _), (_, g2, _) = cases[-1], cases[-2]
    base = ("plan", src, "--simplify", "0", "--cache-dir", tmp_path / "c", "--format", "jsonl")
    start = ("--start", str(s[0]), str(s[1]))
    one = ("--goal", str(g[0]), str(g[1]))
    searched = run_cli(*base, *start, *one, "-q")
    assert searched[0] == 0 and not list(tmp_path.rglob("*.cdtinit"))  # no SetInit was made
    both = run_cli(*base, *start, *one, "--goal", str(g2[0]), str(g2[1]), "-q")
    assert len(list(tmp_path.rglob("*.cdtinit"))) == 1
    from_init = run_cli(*base, *start, *one, "-q")  # now answered from the cached SetInit
    assert searched == from_init
    assert both[1].splitlines()[0] == searched[1].strip()
