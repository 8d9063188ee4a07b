"""Goals a rounding beside a corner's shadow ray are reached round the corner.

A goal placed on the ray from a start (or from one corner) through a corner w of a grid lies,
once its coordinates are rounded to floats, a hair to one side of that ray. On the far side,
the straight segment from the start passes w on its obstacle's side by that hair: the shortest
path bends at w instead, by as little. The ends of the intervals that GetGoal and the
point-to-point search rank are computed, so both once answered such goals straight, through
the corner of a blocked pixel (2 of 905 goals on such rays of random grids, and a goal
(0, 3.8e-30) beside the corner (0, 0)); the candidate that answers in its place is the corner's
own, to rounding the same length. Checked exactly on the raster, against the oracle, and the
search against SetInit.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import shapely
from exact_check import on_segment
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from oracle import shortest_lengths, shortest_path
from raster_check import path_crosses_blocked
from strategies import occupancy_grids

from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import dissect

# Grids (rows bottom up, 1 blocked: row i is y in [i, i + 1]) with a start and a goal a
# rounding beside the shadow ray of a corner: the first beside the domain's corner (0, 0); in
# the next two the straight segment from the start passed a blocked pixel's corner on its
# wrong side; in the last, the search once stopped on a candidate it then turned down, and
# answered 3.0730 for 3.0442 (the corner's candidate had not arrived); in the fifth, the
# search's answer bent at its interval's end, a shadow ray's, by a turn slight enough for the
# traced path to drop the bend and run straight past the corner.
CASES = [
    (
        "01101 01010 00101 00010 00101 00010 11000 00000 01000 00100 00000",
        (2.25, 10.0),
        (0.0, 3.808212972467478e-30),
    ),
    (
        "00010 00000 11011 00001 10000",
        (4.025014618726901, 4.039703948682469),
        (1.3070557308115844, 1.3020291562294575),
    ),
    (
        "000 010 000 000 000 000 000 000 000 000 000",
        (0.6695770714843907, 5.640469668641266),
        (2.3939726528450356, 0.9219627366489269),
    ),
    (
        "0100000010 0000010100 0000000100 1000010010 0000000100 0101100000 1000010001"
        " 0000100000 1010101000",
        (1.7857187817437192, 3.5663054599528783),
        (2.235709340081909, 6.577063994051834),
    ),
    (
        "010101000101 010000010101 000101010000",
        (7.7414468433392685, 0.5377896871087064),
        (3.244810833695766, 1.7312751758705756),
    ),
]


def pixel_map(grid: np.ndarray) -> tuple[list, Map | None]:
    """The grid's pixel-exact free space and its map in the pixel frame (None: no free space)."""
    polys = free_space_from_mask(grid, simplify=0)
    h, w = grid.shape
    if not polys:
        return polys, None
    return polys, Map(topology=dissect(polys, (0, 0, w, h)), frame=Frame.identity())


def check_answers(grid: np.ndarray, start, goals) -> None:
    """Every goal's path from SetInit + GetGoal and from the search stays off the blocked
    pixels, and their lengths agree, with each other and with the oracle's. The oracle's
    floating-point predicates cannot place a goal a rounding beside a ray through a corner
    either: where it answers shorter, its own path must cross a blocked pixel (it passed a
    corner, or a pinch, on the wrong side)."""
    polys, m = pixel_map(grid)
    init = m.set_init(start)
    want = shortest_lengths(polys, start, goals)
    for goal, length in zip(goals, want, strict=True):
        r, p = init.get_goal(goal), m.path(start, goal)
        assert np.isfinite(r.length) == np.isfinite(length) == p.reachable, (start, goal)
        if not r.reachable:
            continue
        # the search and SetInit sum a length through the same waypoints, or an ulp apart
        # where the envelope's order of arrival splits a tie (docs/point_to_point.md)
        assert p.length == pytest.approx(r.length, rel=1e-12), (start, goal, r.path, p.path)
        for res in (r, p):
            assert not path_crosses_blocked(grid, res.path), (start, goal, res.path.tolist())
        init.encoding(r)  # walks the path through the cells: raised on a path through a wall
        assert r.length >= length * (1 - 1e-12), (start, goal, r.length, length)
        if r.length > length * (1 + 1e-9):
            _, path = shortest_path(polys, start, goal)
            assert path_crosses_blocked(grid, path), (start, goal, r.length, length, path)


@pytest.mark.parametrize(("grid", "start", "goal"), CASES)
def test_a_goal_a_rounding_beyond_a_corners_shadow_ray_is_reached_round_it(grid, start, goal):
    rows = [[c == "1" for c in row] for row in grid.split()]
    check_answers(np.array(rows, dtype=bool), start, [goal])


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grid=occupancy_grids(max_side=14), seed=st.integers(0, 2**32 - 1))
def test_goals_on_shadow_rays_of_grid_corners_stay_off_blocked_pixels(grid, seed):
    # floats drawn by numpy, not hypothesis, whose simple values (halves, integers) would put
    # the goals exactly on the rays
    polys = free_space_from_mask(grid, simplify=0)
    if not polys:
        return
    h, w = grid.shape
    rng = np.random.default_rng(seed)
    free = shapely.union_all(polys)
    starts = [tuple(float(v) for v in rng.uniform((0, 0), (w, h))) for _ in range(20)]
    starts = [s for s in starts if free.covers(shapely.Point(s))]
    if not starts:
        return
    start, goals = starts[0], []
    for _ in range(120):
        # beyond a lattice corner c, on the ray from the start or from another lattice point
        c = rng.integers(0, (w + 1, h + 1))
        a = start if rng.random() < 0.5 else rng.integers(0, (w + 1, h + 1))
        d = c - np.asarray(a, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):  # as far as the map's edge
            room = np.where(d > 0, (np.array([w, h]) - c) / d, np.where(d < 0, -c / d, np.inf))
        t = rng.random() * min(float(room.min()), 4.0)
        g = (float(c[0] + t * d[0]), float(c[1] + t * d[1]))
        if t > 0 and 0 <= g[0] <= w and 0 <= g[1] <= h and free.covers(shapely.Point(g)):
            goals.append(g)
    if goals:
        check_answers(grid, start, goals)


@settings(max_examples=100, deadline=None)
@given(grid=occupancy_grids(max_side=10), seed=st.integers(0, 2**32 - 1))
def test_the_cell_walk_turns_a_segment_down_only_where_it_crosses_a_wall(grid, seed):
    # the exact check GetGoal and the search walk a near answer with (CellLocator.sees): a
    # segment from a point of a cell to a corner is seen unless it leaves through a wall, and
    # one that crosses a blocked pixel without running exactly through a corner is not seen
    polys, m = pixel_map(grid)
    if not polys:
        return
    h, w = grid.shape
    rng = np.random.default_rng(seed)
    corners = m.topology.corners
    cells = m.locator.cells
    for _ in range(20):
        x = tuple(float(v) for v in rng.uniform((0, 0), (w, h)))
        held = m.locator.cells_at(x)
        if not held:
            continue
        r = corners[rng.integers(len(corners))]
        seen = cells.segment_seen(held[0], x[0], x[1], float(r[0]), float(r[1]))
        crosses = path_crosses_blocked(grid, [x, tuple(r)])
        exact = [(Fraction(float(p[0])), Fraction(float(p[1]))) for p in (x, r)]
        through_a_corner = any(
            on_segment(*exact, (Fraction(c[0]), Fraction(c[1]))) for c in corners if (c != r).any()
        )
        assert seen or crosses, (x, tuple(r))
        assert not crosses or not seen or through_a_corner, (x, tuple(r))
