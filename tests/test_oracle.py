"""Tests of the test oracle, the raster check, the strategies and the MovingAI reader.

Expected answers are derived here by geometry, or checked between independent methods.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from data_paths import data_file
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from movingai_scen import load_cases, read_map
from oracle import (
    path_is_valid,
    path_length,
    pixel_polygons,
    shortest_length,
    shortest_lengths,
    shortest_path,
)
from raster_check import path_crosses_blocked
from strategies import free_points, occupancy_grids, polygon_maps

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))

WORLD = shapely.box(0, 0, 10, 10)
# two boxes meeting only at the corner (5, 5): free space pinches there
PINCHED = WORLD.difference(shapely.union_all([shapely.box(2, 2, 5, 5), shapely.box(5, 5, 8, 8)]))


def test_convex_map_is_a_straight_line():
    hexagon = shapely.Polygon(
        [(math.cos(a) * 5, math.sin(a) * 5) for a in np.arange(6) / 3 * math.pi]
    )
    rng = np.random.default_rng(3)
    pts = [p for p in rng.uniform(-4, 4, (40, 2)) if hexagon.covers(shapely.Point(p))]
    got = shortest_lengths([hexagon], pts[0], pts[1:])
    np.testing.assert_allclose(got, [math.dist(pts[0], p) for p in pts[1:]], rtol=1e-12)


@pytest.mark.parametrize("sy, gy", [(5.0, 5.0), (3.0, 6.0), (7.5, 2.5)])
def test_one_box_takes_the_shorter_side(sy, gy):
    x0, y0, x1, y1 = 4.0, 2.0, 6.0, 8.0
    free = WORLD.difference(shapely.box(x0, y0, x1, y1))
    s, g = (1.0, sy), (9.0, gy)
    # over the top (y = y1) or under the bottom (y = y0): start -> two corners -> goal
    sides = [math.dist(s, (x0, y)) + (x1 - x0) + math.dist((x1, y), g) for y in (y0, y1)]
    assert shortest_length([free], s, g) == pytest.approx(min(sides), rel=1e-12)
    length, path = shortest_path([free], s, g)
    assert path[0] == s and path[-1] == g
    assert path_length(path) == pytest.approx(length, rel=1e-12)
    assert path_is_valid([free], path)


def test_pinch_point_blocks_the_straight_line():
    s, g = (4.0, 6.0), (6.0, 4.0)  # the segment between them runs through the pinch (5, 5)
    around = 2 * math.dist((4, 6), (5, 8)) + 6  # around either box: symmetric detours
    assert shortest_length([PINCHED], s, g) == pytest.approx(around, rel=1e-12)
    opened = WORLD.difference(
        shapely.union_all([shapely.box(2, 2, 5, 5), shapely.box(5.5, 5.5, 8, 8)])
    )
    assert shortest_length([opened], s, g) == pytest.approx(math.dist(s, g), rel=1e-12)


def test_path_validity_at_a_pinch_point():
    assert not path_is_valid([PINCHED], [(4, 6), (6, 4)])  # straight through
    assert not path_is_valid([PINCHED], [(4, 6), (5, 5), (6, 4)])  # bends from wedge to wedge
    assert path_is_valid([PINCHED], [(4, 6), (5, 5), (4, 9)])  # touches and stays in its wedge
    assert not path_is_valid([PINCHED], [(1, 1), (3, 3)])  # into an obstacle
    assert path_is_valid([PINCHED], [(0, 0), (10, 0), (10, 10)])  # along the border


def test_pixel_pinch_blocks_and_collinear_corners_do_not():
    diagonal = np.array([[True, False], [False, True]])
    assert shortest_length(pixel_polygons(diagonal), (1.5, 0.5), (0.5, 1.5)) == math.inf
    # a row of blocked pixels: the best path runs straight through their collinear corners
    row = np.zeros((3, 9), bool)
    row[1, 1::2] = True
    polys = pixel_polygons(row)
    for prune in (True, False):
        assert shortest_lengths(polys, (0, 1), [(9, 1)], prune=prune)[0] == 9.0
    # between the pixels: up to the corner (1, 1), straight past every corner, down again
    expected = 2 * math.dist((0.5, 1.5), (1, 1)) + 7
    for prune in (True, False):
        got = shortest_lengths(polys, (0.5, 1.5), [(8.5, 1.5)], prune=prune)[0]
        assert got == pytest.approx(expected, rel=1e-12)


def test_outside_points_have_no_path():
    assert shortest_length([PINCHED], (3, 3), (9, 9)) == math.inf
    assert shortest_length([PINCHED], (1, 1), (11, 1)) == math.inf


@SETTINGS
@given(st.data())
def test_oracle_on_random_polygon_maps(data):
    polys, _ = data.draw(polygon_maps())
    s, g, m = (data.draw(free_points(polys)) for _ in range(3))
    pruned = shortest_lengths(polys, s, [g, m])
    full = shortest_lengths(polys, s, [g, m], prune=False)
    np.testing.assert_allclose(pruned, full, rtol=1e-12)
    length, path = shortest_path(polys, s, g)
    back = shortest_length(polys, g, s)
    if math.isinf(length):
        assert path is None and math.isinf(back)
        return
    assert length >= math.dist(s, g) * (1 - 1e-12)
    assert back == pytest.approx(length, rel=1e-9)
    assert path_is_valid(polys, path)
    assert path_length(path) == pytest.approx(length, rel=1e-12)
    via = shortest_length(polys, s, m) + shortest_length(polys, m, g)
    assert length <= via * (1 + 1e-12)


@SETTINGS
@given(occupancy_grids(max_side=14), st.data())
def test_oracle_paths_respect_the_raster(occupied, data):
    free = np.argwhere(~occupied)
    if len(free) == 0:
        return
    polys = pixel_polygons(occupied)
    (r0, c0), (r1, c1) = (free[data.draw(st.integers(0, len(free) - 1))] for _ in range(2))
    length, path = shortest_path(polys, (c0 + 0.5, r0 + 0.5), (c1 + 0.5, r1 + 0.5))
    if path is not None:
        assert not path_crosses_blocked(occupied, path)


def _grid_point(h: int, w: int) -> st.SearchStrategy:
    """Points of the image with many lattice and grid-line coordinates (the hard cases)."""
    coord = st.one_of(
        st.integers(0, 4 * 16).map(lambda k: k / 4),
        st.floats(0, 16, allow_nan=False),
    )
    return st.tuples(coord.map(lambda x: min(x, w)), coord.map(lambda y: min(y, h)))


@SETTINGS
@given(occupancy_grids(max_side=12), st.data())
def test_raster_check_agrees_with_polygon_validity(occupied, data):
    """Two independent exact methods: the raster walk and shapely on pixel polygons."""
    h, w = occupied.shape
    path = data.draw(st.lists(_grid_point(h, w), min_size=2, max_size=3))
    polys = pixel_polygons(occupied)
    assert path_crosses_blocked(occupied, path) == (not polys or not path_is_valid(polys, path))


def test_raster_check_hard_cases():
    occ = np.zeros((4, 4), bool)
    occ[1, 1] = occ[2, 2] = True  # blocked pixels meeting at the lattice point (2, 2)
    assert path_crosses_blocked(occ, [(0.5, 3.5), (3.5, 0.5)])  # diagonal through the pinch
    assert path_crosses_blocked(occ, [(2, 0), (2, 4)])  # grid line through the pinch
    assert path_crosses_blocked(occ, [(1.5, 3.5), (2, 2), (3.5, 0.5)])  # bends through it
    assert not path_crosses_blocked(occ, [(2.5, 1.5), (2, 2), (2.9, 1.1)])  # bends in one pixel
    assert not path_crosses_blocked(occ, [(1, 0), (1, 4)])  # along blocked pixels' edges
    assert path_crosses_blocked(occ, [(0.5, 0.5), (-0.25, 0.5)])  # leaves the image
    assert not path_crosses_blocked(occ, [(0, 0), (0, 4), (4, 4)])  # along the border
    pair = np.zeros((4, 4), bool)
    pair[1, 1:3] = True
    assert path_crosses_blocked(pair, [(2, 0), (2, 4)])  # between two blocked pixels
    assert not path_crosses_blocked(pair, [(0, 2), (4, 2)])  # under both, along their edge
    tiny = 2.0**-40
    assert path_crosses_blocked(pair, [(0.5, 1), (3.5, 1 + tiny)])  # rises into them
    assert not path_crosses_blocked(pair, [(0.5, 1 - tiny), (3.5, 1 - tiny)])  # just above
    assert not path_crosses_blocked(pair, [(0, 1 - tiny), (4, 1)])  # meets the top edge's end


def test_read_map_handles_crlf(tmp_path):
    text = "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.@G\r\nTS.\r\n"
    (tmp_path / "m.map").write_bytes(text.encode())
    np.testing.assert_array_equal(
        read_map(tmp_path / "m.map"), [[False, True, False], [True, False, False]]
    )


@pytest.mark.parametrize("name", ["da2/ht_store.map", "dao/den403d.map"])
def test_polyanya_lengths_match_the_oracle(name):
    occupied, cases = load_cases(data_file(f"movingai-polyanya/{name}"))
    polys = pixel_polygons(occupied)
    rng = np.random.default_rng(0)
    for i in rng.choice(len(cases), 8, replace=False):
        s, g, expected = cases[i]
        assert shortest_length(polys, s, g) == pytest.approx(expected, abs=1e-6), (i, s, g)


def test_polyanya_unreachable_rows():
    occupied, cases = load_cases(data_file("movingai-polyanya/dao/lak519d.map"))
    unreachable = [c for c in cases if math.isinf(c[2])][:2]
    assert unreachable
    polys = pixel_polygons(occupied)
    for s, g, _ in unreachable:
        assert shortest_length(polys, s, g) == math.inf
