"""Homotopy decided exactly: the encoding of every answered goal names its class and round-
trips through --in-class bit for bit, the funnel matches an independent rational reference
(tests/class_reference.py) with starts on cutlines and collinear portal ends, the first
alternative is get-goal's answer, and several sources give the minimum of single ones."""

from __future__ import annotations

import json
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
import shapely
from class_reference import k_shortest_classes, sides, sleeve_path
from cli_run import run_cli
from data_paths import data_file
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from movingai_scen import load_cases
from raster_check import path_crosses_blocked
from strategies import free_points, occupancy_grids, polygon_maps

import cdt_cli
from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import dissect
from cdt_cli.planning.homotopy import canonical_walk, check_walk, graph_of, reduce_walk

MAPS = Path(__file__).resolve().parents[1] / "maps"


def slow(n: int):
    return settings(max_examples=n, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _polygon_map(boxes, size=300.0) -> Map:
    free = shapely.difference(shapely.box(0, 0, size, size), shapely.union_all(boxes))
    polys = [p for p in shapely.get_parts(free) if p.area > 0]
    return Map(topology=dissect(polys, (0, 0, size, size)), frame=Frame.identity("geojson"))


def _cells_sampled(m: Map, p, q, n=20000) -> list[int]:
    """The cells a segment visits, by locating many points along it (no walk)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    cells = m.locate(np.asarray(p) + t * (np.asarray(q) - np.asarray(p)))
    return [int(c) for i, c in enumerate(cells) if i == 0 or c != cells[i - 1]]


def _is_subsequence(small: list[int], big: list[int]) -> bool:
    it = iter(big)
    return all(c in it for c in small)


def check_round_trip(init, goals) -> None:
    """For every answered goal: its encoding is a walk of the cell graph from the start to
    the goal, the funnel of that class is the optimum (so the encoding names the optimum's
    class), and --in-class gives get-goal's path and length back bit for bit."""
    m = init.map
    graph = graph_of(m)
    s = tuple(m.to_local([init.start])[0].tolist())
    for r in init.get_goals(goals):
        if not r.reachable:
            continue
        enc = init.encoding(r)
        g = tuple(m.to_local([r.goal])[0].tolist())
        check_walk(graph, m.locator, s, g, enc)
        funnel = m.shortest_in_class(init.start, r.goal, enc)
        assert funnel.length == pytest.approx(r.length, rel=1e-9, abs=1e-9), (r.goal, enc)
        back = init.shortest_in_class(r.goal, enc)
        assert back.length == r.length and np.array_equal(back.path, r.path)
        first = init.alternatives(r.goal, 1)[0]
        assert first.length == r.length and np.array_equal(first.path, r.path)
        assert first.encoding == canonical_walk(graph, m.locator, s, g, enc)


def test_encoding_of_a_long_straight_segment_lists_every_cell(tmp_path):
    """Issue 19 item 4: cluttered, start (500, 500), goal (805, 808) printed [111, 157]."""
    m = cdt_cli.build_map(MAPS / "cluttered.png")
    m.save(tmp_path / "c.cdtmap")
    init = m.set_init((500.0, 500.0))
    init.save(tmp_path / "c.cdtinit")
    goal = ("--goal", "805", "808")
    code, out, err = run_cli(
        "get-goal", tmp_path / "c.cdtinit", *goal, "--encoding", "--format", "jsonl"
    )
    assert code == 0, err
    best = json.loads(out)
    assert best["path"] == [[500.0, 500.0], [805.0, 808.0]]
    sampled = _cells_sampled(m, (500.0, 500.0), (805.0, 808.0))
    assert len(sampled) > 2 and _is_subsequence(sampled, best["encoding"])
    enc = ",".join(map(str, best["encoding"]))
    code, out, err = run_cli(
        "get-goal", tmp_path / "c.cdtinit", *goal, "--in-class", enc, "--format", "jsonl"
    )
    assert code == 0, err
    row = json.loads(out)
    assert row["length"] == best["length"] and row["path"] == best["path"]
    rng = np.random.default_rng(19)
    pts = rng.uniform(0, 1000, (400, 2))
    check_round_trip(init, pts[m.locate(pts) >= 0][:60])


# Four boxes in [0, 300]^2 whose dissection has the cutline (0, 0)-(50, 50); found by drawing
# such maps at random, where the float funnel with the start on that cutline answered
# 379.485 as the optimum (get-goal: 375.928) and missed two of the six best classes.
FOUR_BOXES = [(50, 50, 82, 106), (107, 221, 138, 249), (145, 132, 183, 164), (138, 65, 151, 88)]


def test_alternatives_with_the_start_on_a_cutline_match_the_rational_reference():
    m = _polygon_map([shapely.box(*b) for b in FOUR_BOXES])
    t = m.topology
    ends = [sorted(map(tuple, t.corners[c].tolist())) for c in t.cutlines]
    assert [(0.0, 0.0), (50.0, 50.0)] in ends
    s, g = (20.0, 20.0), (280.0, 280.0)
    init = m.set_init(s)
    alts = init.alternatives(g, 6)
    graph = graph_of(m)
    origin, target = min(m.locator.cells_at(s)), min(m.locator.cells_at(g))
    ref = k_shortest_classes(graph, origin, target, s, g, 12)
    assert [a.length for a in alts] == pytest.approx([r[0] for r in ref[:6]], rel=1e-12)
    assert [a.encoding for a in alts] == [r[1] for r in ref[:6]]
    best = init.get_goal(g)
    assert alts[0].length == best.length and np.array_equal(alts[0].path, best.path)
    for a in alts:
        assert a.path[0].tolist() == list(s) and a.path[-1].tolist() == list(g)


def _small_map(data, hole: bool = False) -> tuple[Map, list, object]:
    """A random raster or polygon map (identity frame), its free polygons and the grid (or
    None); ``hole``: a raster has a 2x2 obstacle with free pixels all round it."""
    if data.draw(st.booleans(), label="raster"):
        grid = data.draw(occupancy_grids(max_side=14))
        if hole and min(grid.shape) >= 6:
            r = data.draw(st.integers(1, grid.shape[0] - 5))
            c = data.draw(st.integers(1, grid.shape[1] - 5))
            grid[r : r + 4, c : c + 4] = False
            grid[r + 1 : r + 3, c + 1 : c + 3] = True
        polys = free_space_from_mask(grid, simplify=0)
        h, w = grid.shape
        bounds = (0, 0, w, h)
    else:
        grid = None
        polys, bounds = data.draw(polygon_maps(max_obstacles=4))
    if not polys:
        return None, [], None
    return Map(topology=dissect(polys, bounds), frame=Frame.identity()), polys, grid


def _map_and_points(data, n: int) -> tuple[Map | None, list]:
    """A random small map and up to n distinct free points drawn on it."""
    m, polys, _ = _small_map(data)
    if m is None:
        return None, []
    pts = [data.draw(free_points(polys)) for _ in range(n)]
    return m, list(dict.fromkeys(p for p in pts if m.locate([p])[0] >= 0))


@slow(80)
@given(data=st.data())
def test_every_answered_goal_round_trips_through_its_encoding(data):
    m, pts = _map_and_points(data, 6)
    if len(pts) < 2:
        return
    init = m.set_init(pts[0])
    check_round_trip(init, np.array(pts[1:]))


@slow(40)
@given(data=st.data())
def test_alternatives_are_the_k_shortest_classes_of_a_brute_force_reference(data):
    m, polys, grid = _small_map(data, hole=True)
    if m is None or m.topology.n_cells > 40 or not m.topology.component_holes.any():
        return  # small maps with an obstacle to go round
    pts = [data.draw(free_points(polys)) for _ in range(2)]
    if any(m.locate([p])[0] < 0 for p in pts) or pts[0] == pts[1]:
        return
    s, g = pts
    origin, target = min(m.locator.cells_at(s)), min(m.locator.cells_at(g))
    if m.topology.cell_component[origin] != m.topology.cell_component[target]:
        return
    assume(check_alternatives(m, grid, s, g, 4))


def check_alternatives(m: Map, grid, s, g, k: int) -> bool:
    """``alternatives(g, k)`` from s are the k shortest classes of the brute-force reference
    (False where the reference would walk too deep to run)."""
    graph = graph_of(m)
    alts = m.set_init(s).alternatives(g, k)
    # the reference enumerates every reduced walk as long as the longest alternative's, so
    # it sees them all, and any shorter class the search would have missed; from each side of
    # a start or goal on a pinch
    depth = max(len(a.encoding) for a in alts)
    if depth > 11:
        return False
    origins, targets = sides(graph, m.locator.cells_at(s)), sides(graph, m.locator.cells_at(g))
    ref = k_shortest_classes(graph, origins, targets, s, g, depth)
    k = min(k, len(ref))
    assert len(alts) == k
    assert [a.length for a in alts] == pytest.approx([r[0] for r in ref[:k]], rel=1e-9, abs=1e-9)
    by_walk = {tuple(w): length for length, w in ref}
    for a in alts:
        assert reduce_walk(a.encoding) == a.encoding
        assert by_walk[tuple(a.encoding)] == pytest.approx(a.length, rel=1e-9, abs=1e-9)
        portals = [
            graph.portals[x][y] for x, y in zip(a.encoding[:-1], a.encoding[1:], strict=True)
        ]
        assert sleeve_path(s, g, portals)[0] == pytest.approx(a.length, rel=1e-9, abs=1e-9)
        if grid is not None:
            assert not path_crosses_blocked(grid, a.path)
    return True


def test_alternatives_from_a_pinch_end_when_one_side_cannot_reach_the_goal():
    """The start (1, 5) is a pinch (two blocked pixels touch at their corners) and the goal
    (0.625, 5) beside it lies on one side only: no walk from the other side reaches it, and
    the walks round that side's hole never ended (minutes, to the expansion budget)."""
    rows = ["######", ".....#", "#.##.#", "..##.#", "#....#", ".#.#.#", ".#.#.#", ".#.#.#"]
    grid = np.array([[c == "#" for c in r] for r in rows])  # a 2x2 hole, free all round it
    m = Map(
        topology=dissect(free_space_from_mask(grid, simplify=0), (0, 0, 6, 8)),
        frame=Frame.identity(),
    )
    assert len(m.locator.cells_at((1.0, 5.0))) == 2  # on the pinch
    t0 = time.perf_counter()
    assert check_alternatives(m, grid, (1.0, 5.0), (0.625, 5.0), 4)
    assert time.perf_counter() - t0 < 10.0


@slow(40)
@given(data=st.data())
def test_several_sources_give_the_minimum_of_single_ones_bit_for_bit(data):
    m, pts = _map_and_points(data, 8)
    if len(pts) < 4:
        return
    starts, goals = pts[:3], np.array(pts[3:])
    multi = m.set_init(np.array(starts)).distances(goals)
    single = np.min([m.set_init(s).distances(goals) for s in starts], axis=0)
    assert multi.tolist() == single.tolist()


def test_movingai_alternatives_1_is_get_goal_and_every_encoding_round_trips():
    """Issue 19 item 6: --alternatives 1 on a MovingAI map ended "unreachable" for a goal that
    get-goal reaches. Polyanya's optimum is the independent length."""
    occupied, cases = load_cases(data_file("movingai-polyanya/dao/brc000d.map"))
    polys = free_space_from_mask(occupied, simplify=0)
    h, w = occupied.shape
    m = Map(topology=dissect(polys, (0, 0, w, h)), frame=Frame.identity())
    by_start = defaultdict(list)
    for s, g, length in cases:
        if np.isfinite(length):
            by_start[s].append((g, length))
    for s, rows in list(by_start.items())[:3]:
        init = m.set_init(s)
        for g, length in rows[:12]:
            (first,) = init.alternatives(g, 1)
            best = init.get_goal(g)
            assert first.length == best.length and np.array_equal(first.path, best.path)
            assert first.length == pytest.approx(length, rel=1e-6)
        check_round_trip(init, np.array([g for g, _ in rows[:12]]))
        g = rows[-1][0]
        alts = init.alternatives(g, 3)
        assert alts[0].length == init.get_goal(g).length
        assert [a.length for a in alts] == sorted(a.length for a in alts)
        assert len({tuple(a.encoding) for a in alts}) == len(alts) == 3
        for a in alts:
            assert not path_crosses_blocked(occupied, a.path)


def test_a_start_on_a_pinch_that_is_also_the_goal_stays_put_once():
    """Walks from both sides of a pinch end on the start when it is the goal: the path that
    does not move is one class (it leaves by neither side), listed once; the other classes are
    the reference's, one per curve, shortest first."""
    boxes = [shapely.box(0.5, 0.75, 1.5, 1.25), shapely.box(1.5, 1.25, 2.5, 2.25)]
    free = shapely.difference(shapely.box(0, 0, 8, 8), shapely.union_all(boxes))
    m = Map(topology=dissect([free], (0, 0, 8, 8)), frame=Frame.identity())
    p = (1.5, 1.25)
    alts = m.set_init(p).alternatives(p, 4)
    curves = [tuple(map(tuple, a.path.tolist())) for a in alts]
    assert len(set(curves)) == len(curves) == 4
    assert [a.length for a in alts].count(0.0) == 1
    graph = graph_of(m)
    origins = sides(graph, m.locator.cells_at(p))
    assert len(origins) == 2
    ref, seen = [], set()
    for _, walk in k_shortest_classes(graph, origins, origins, p, p, 8):
        portals = [graph.portals[a][b] for a, b in zip(walk[:-1], walk[1:], strict=True)]
        length, path = sleeve_path(p, p, portals)
        curve = tuple((float(x), float(y)) for x, y in path)
        if curve not in seen:
            seen.add(curve)
            ref.append(length)
    assert [a.length for a in alts] == pytest.approx(ref[:4], rel=1e-9)


def test_alternatives_come_shortest_first_past_two_holes_touching_at_a_point():
    """A sample of a gate that rounds back into the cell the walk leaves, with the apex at the
    gate's other end, once made the funnel go out to the gate's far end and back: that walk's
    bound was too high and its class (75.08) came after a longer one (76.48)."""
    circle = shapely.Point(20, 20).buffer(12, quad_segs=24)
    left = shapely.Polygon([(5, 30), (8, 30), (6.5, 34)])
    right = shapely.Polygon([(8, 30), (11, 30), (9.5, 34)])  # touches ``left`` at (8, 30)
    m = _polygon_map([circle, left, right], size=40.0)
    got = [a.length for a in m.set_init((0.5, 1.25)).alternatives((21.5, 1.0), 4)]
    assert got == sorted(got), got
    assert got[1:3] == pytest.approx([75.0755906, 76.4771389], rel=1e-7), got


@pytest.mark.parametrize(
    ("s", "goal"), [((0.0, 0.0), (1.5, 1.25)), ((0.0, 0.0), (1.5, 1.0)), ((1.5, 1.25), (6.0, 7.0))]
)
def test_alternatives_reach_a_goal_on_a_pinch_from_both_sides(s, goal):
    """Two boxes touching at (1.5, 1.25): a goal there is reached from below the pinch
    (the shortest path) and from above it, and the classes from both sides are listed,
    shortest first (only the optimum came from the other side of the pinch before); a start
    there leaves by both sides. A goal beside the pinch has one side."""
    boxes = [shapely.box(0.5, 0.75, 1.5, 1.25), shapely.box(1.5, 1.25, 2.5, 2.25)]
    free = shapely.difference(shapely.box(0, 0, 8, 8), shapely.union_all(boxes))
    m = Map(topology=dissect([free], (0, 0, 8, 8)), frame=Frame.identity())
    init = m.set_init(s)
    alts = init.alternatives(goal, 4)
    graph = graph_of(m)
    cells = m.locator.cells_at(goal)
    assert len(sides(graph, cells)) == (2 if goal == (1.5, 1.25) else 1)
    assert len(sides(graph, m.locator.cells_at(s))) == (2 if s == (1.5, 1.25) else 1)
    depth = max(len(a.encoding) for a in alts)
    origins = sides(graph, m.locator.cells_at(s))
    ref = k_shortest_classes(graph, origins, sides(graph, cells), s, goal, depth)
    assert [a.length for a in alts] == pytest.approx([r[0] for r in ref[:4]], rel=1e-9)
    assert alts[0].length == init.get_goal(goal).length
