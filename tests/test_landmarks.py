"""The point-to-point search with landmarks answers as without them, and as a whole SetInit.

Landmarks (planning/landmarks.py) only raise the keys of the search's queue, by a lower bound
on the rest of each path that holds by the triangle inequality; the answers must not move:

- every scenario line of four MovingAI maps, bit for bit like SetInit + GetGoal (lengths and
  paths), with landmarks read from a query's first settled root and from the default one on,
  and with fewer roots settled over the lines than without them;
- random polygon maps (hypothesis), with 1-4 landmarks and components the landmarks do not
  reach, against SetInit and the independent oracle;
- a goal at a pinch, where the triangle inequality fails (it reads no landmark);
- a map builds its landmarks at LANDMARK_QUERIES queries, and refuses malformed ones.
"""

from __future__ import annotations

import gc

import numpy as np
import pytest
import shapely
from data_paths import data_file
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from movingai_scen import load_cases
from strategies import free_points, polygon_maps
from test_point_to_point import check_against_oracle, check_like_setinit, grid_map

from cdt_cli.api import Map
from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.mesh.dissection import dissect
from cdt_cli.planning._point_to_point import LANDMARKS_AFTER, LANDMARKS_MAX
from cdt_cli.planning.landmarks import LANDMARK_QUERIES, LANDMARKS


def settled_over(m: Map, cases) -> int:
    """Roots the search settles over every scenario line."""
    p2p, total = m.point_to_point, 0
    for s, g, _ in cases:
        p2p.length(s, g)
        total += p2p.search.settled
    return total


@pytest.mark.parametrize("after", [1, LANDMARKS_AFTER])
@pytest.mark.parametrize("name", ["dao/lak519d", "dao/brc000d", "dao/orz303d", "da2/ht_keep"])
def test_every_scenario_line_with_landmarks_bit_for_bit_like_setinit(name, after):
    occupied, cases = load_cases(data_file(f"movingai-polyanya/{name}.map"))
    plain = settled_over(grid_map(occupied), cases)
    m = grid_map(occupied)
    m.use_landmarks(after=after)
    assert m.point_to_point.search.landmarks == LANDMARKS
    by_start: dict[tuple, list] = {}
    for s, g, _ in cases:
        by_start.setdefault(tuple(s), []).append(tuple(g))
    for s, goals in by_start.items():
        check_like_setinit(m, s, goals)
    assert settled_over(m, cases) < plain  # the bound is read, and it prunes


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_polygon_maps_with_landmarks_like_setinit_and_the_oracle(data):
    # obstacles touching at corners split the free space: landmarks in the largest component
    # bound nothing in the others (their distances there are inf)
    polys, bounds = data.draw(polygon_maps())
    start = data.draw(free_points(polys))
    goals = [data.draw(free_points(polys)) for _ in range(data.draw(st.integers(1, 5)))]
    k = data.draw(st.integers(1, LANDMARKS))
    check_against_oracle(polys, bounds, start, goals, landmarks=k)


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_a_goal_at_a_pinch_reads_no_landmark(k):
    # a hole touching the outer wall at (2, 1.5): a landmark above the hole reaches that point
    # from one wedge, and no path goes on through it into the other, so |d(L, x) - d(L, v)|
    # bounds nothing there (it keyed the corner (3, 1) past the answer, which then went round
    # by (2.25, 1.25): 4.3237 for 4.2976; found by the random test above)
    free = shapely.from_wkt(
        "POLYGON ((0 8, 8 8, 8 0, 0 0, 0 0.5, 2 0.5, 2 1.125, 3 1, 2.25 1.25, 2 1.25, 2 1.5,"
        " 0 1.5, 0 8), (3 1.5, 3 2.5, 2 2.5, 2 1.5, 3 1.5))"
    )
    pinch = (2.0, 1.5)
    check_against_oracle([free], (0, 0, 8, 8), (0.0, 0.0), [pinch, (2.0, 1.25)], landmarks=k)
    check_against_oracle([free], (0, 0, 8, 8), (5.0, 5.0), [pinch, (0.0, 0.0)], landmarks=k)


def test_a_map_builds_its_landmarks_after_many_queries():
    occupied, cases = load_cases(data_file("movingai-polyanya/da2/ht_store.map"))
    m = grid_map(occupied)
    starts = np.array([s for s, _, _ in cases], dtype=float)
    goals = np.array([g for _, g, _ in cases], dtype=float)
    before, _ = m.lengths(starts, goals)
    assert m.point_to_point.search.landmarks == 0  # fewer queries: no SetInit spent on them
    n = LANDMARK_QUERIES - len(cases)
    reps = -(-n // len(cases))
    m.lengths(np.tile(starts, (reps, 1))[:n], np.tile(goals, (reps, 1))[:n])
    assert m.point_to_point.search.landmarks == LANDMARKS
    after, _ = m.lengths(starts, goals)
    assert np.array_equal(before, after)


def many_queries(m: Map) -> np.ndarray:
    """LANDMARK_QUERIES queries on ``m`` in one call (a corner of the map to its others)."""
    h, w = 6, 6
    goals = np.array([[x + 0.5, y + 0.5] for x in range(w) for y in range(h)], dtype=float)
    goals = np.tile(goals, (-(-LANDMARK_QUERIES // len(goals)), 1))[:LANDMARK_QUERIES]
    length, _ = m.lengths(np.tile([0.5, 0.5], (len(goals), 1)), goals)
    return length


def walled() -> Map:
    occupied = np.zeros((6, 6), bool)
    occupied[1:5, 2] = occupied[1, 2:5] = True
    return grid_map(occupied)


def test_a_large_map_builds_no_landmarks_by_itself(monkeypatch):
    # four landmarks hold some 1.3 kB a corner: past LANDMARK_MAX_CORNERS only when asked
    monkeypatch.setattr("cdt_cli.planning.point_to_point.LANDMARK_MAX_CORNERS", 4)
    m = walled()
    want = many_queries(walled())
    assert np.array_equal(many_queries(m), want)
    assert m.point_to_point.search.landmarks == 0
    m.use_landmarks()
    assert m.point_to_point.search.landmarks == LANDMARKS


def test_landmarks_over_the_setinit_budget_leave_the_answers_alone(monkeypatch):
    def over_budget(self, local):
        raise CdtError("the init needs more than 10 envelope pieces")

    want = many_queries(walled())
    monkeypatch.setattr(Map, "_landmark", over_budget)
    m = walled()
    assert np.array_equal(many_queries(m), want)
    assert m.point_to_point.search.landmarks == 0


def test_landmarks_that_do_not_fit_the_map_are_refused():
    m = grid_map(np.zeros((6, 6), bool))
    search = m.point_to_point.search
    n = len(m.topology.corners)
    pinch = np.zeros(n, dtype=np.uint8)
    with pytest.raises(ValueError, match="set_landmarks"):
        search.set_landmarks([], np.zeros((n + 1, 0)), pinch)
    with pytest.raises(ValueError, match="set_landmarks"):
        search.set_landmarks([], np.zeros((n, 0)), pinch[1:])
    with pytest.raises(TypeError, match="GoalEvaluator"):
        search.set_landmarks([object()], np.zeros((n, 1)), pinch)
    with pytest.raises(ValueError, match="after"):
        search.set_landmarks([], np.zeros((n, 0)), pinch, 0)


@pytest.mark.parametrize(("k", "after"), [(-1, 8), (LANDMARKS_MAX + 1, 8), (4, 0)])
def test_a_landmark_count_out_of_range_is_refused_before_any_setinit(k, after, monkeypatch):
    def no_setinit(self, local):
        raise AssertionError("a SetInit was spent on a call that is refused")

    m = walled()
    monkeypatch.setattr(Map, "_landmark", no_setinit)
    with pytest.raises(ValueError, match="landmarks"):
        m.use_landmarks(k, after=after)
    assert m.point_to_point.search.landmarks == 0


def test_a_refused_landmark_leaves_the_ones_in_use():
    # the search borrows each landmark's GetGoal: a refused call must not have swapped any
    m = walled()
    m.use_landmarks(2, after=1)
    want = many_queries(walled())
    search = m.point_to_point.search
    other = m.set_init((5.5, 5.5)).planner  # a GetGoal from another point than landmark 0
    with pytest.raises(TypeError):
        n = len(m.topology.corners)
        search.set_landmarks([other, object()], np.zeros((n, 2)), np.zeros(n, dtype=np.uint8))
    del other
    gc.collect()
    assert search.landmarks == 2
    assert np.array_equal(many_queries(m), want)


def test_no_landmarks_on_a_map_without_reflex_corners():
    m = Map(topology=dissect([shapely.box(0, 0, 10, 5)], (0, 0, 10, 5)), frame=Frame.identity())
    m.use_landmarks()
    assert m.point_to_point.search.landmarks == 0
    assert m.path((1.0, 1.0), (9.0, 4.0)).length == pytest.approx(np.hypot(8, 3))
