"""Tests of the test oracle, the raster check, the strategies and the MovingAI reader.

Expected answers are derived here by geometry, or checked between independent methods.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable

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
from shapely import Polygon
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
    # s -> m -> g is a path only where the two halves join in one wedge at m: a point exactly
    # at a pinch point is reachable from every wedge there, so the triangle inequality through
    # it does not hold (see test_no_triangle_inequality_through_a_pinch_point)
    to_m, to_m_path = shortest_path(polys, s, m)
    from_m, from_m_path = shortest_path(polys, m, g)
    if math.isinf(to_m + from_m):
        return
    joined = [*to_m_path, *from_m_path[1:]]
    if not path_is_valid(polys, joined):
        assert any(_pinch_points(p).tolist().count(list(m)) for p in polys), (m, joined)
        return
    assert length <= (to_m + from_m) * (1 + 1e-12)


def _vertices_and_edges(poly: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Unique vertices of all rings, and every boundary edge as a segment."""
    rings = [np.asarray(r.coords)[:, :2] for r in (poly.exterior, *poly.interiors)]
    edges = [shapely.linestrings(np.stack([r[:-1], r[1:]], axis=1)) for r in rings]
    return np.unique(np.concatenate(rings), axis=0), np.concatenate(edges)


def _pinch_points(poly: Polygon) -> np.ndarray:
    """Vertices on more than two boundary edges: where the boundary touches itself."""
    verts, edges = _vertices_and_edges(poly)
    on = np.array([shapely.intersects(edges, shapely.Point(v)).sum() for v in verts])
    return verts[on > 2]


def _wedges_at(poly: Polygon, p: np.ndarray) -> tuple[Callable[[np.ndarray], int | None], int]:
    """The wedges of free space at a pinch point, as the pieces of the free space inside a thin
    annulus around it (no ring orientation, no angles): a function telling which wedge a
    direction leaving p enters (None: an obstacle), and the number of wedges."""
    _, edges = _vertices_and_edges(poly)
    here = shapely.Point(p)
    r = 0.5 * float(shapely.distance(edges[~shapely.intersects(edges, here)], here).min())
    annulus = here.buffer(r, quad_segs=64).difference(here.buffer(r / 2, quad_segs=64))
    pieces = [q for q in shapely.get_parts(poly.intersection(annulus)) if q.area > 0]

    def wedge(d: np.ndarray) -> int | None:
        probe = shapely.Point(p + 0.75 * r * d / math.hypot(*d))
        gap = [q.distance(probe) for q in pieces]
        k = int(np.argmin(gap))
        return k if gap[k] < 1e-9 * max(r, 1.0) else None

    return wedge, len(pieces)


def _brute_length(polys: list[Polygon], s: tuple, g: tuple) -> float:
    """Shortest length by a second, independent brute force: Dijkstra over every ring vertex
    (one node per wedge at a pinch point) plus s and g, a segment usable iff GEOS says the
    closed polygon covers it, no pinch point lies inside it, and it leaves each pinch end
    through that node's wedge. A point at a pinch point belongs to all its wedges."""
    s, g = np.asarray(s, float), np.asarray(g, float)
    best = math.inf
    for poly in polys:
        if not (poly.covers(shapely.Point(s)) and poly.covers(shapely.Point(g))):
            continue
        if (s == g).all():
            return 0.0
        verts, _ = _vertices_and_edges(poly)
        pinches = _pinch_points(poly)
        pts = np.unique(np.vstack([verts, s, g]), axis=0)
        wedge_fn, nodes_of, count = {}, [], 0  # nodes_of[point]: {wedge or None: node}
        for k, q in enumerate(pts):
            keys: list[int | None] = [None]
            if (pinches == q).all(axis=1).any():
                wedge_fn[k], n = _wedges_at(poly, q)
                keys = list(range(n))
            nodes_of.append({w: count + t for t, w in enumerate(keys)})
            count += len(keys)
        i, j = np.triu_indices(len(pts), 1)
        lines = shapely.linestrings(np.stack([pts[i], pts[j]], axis=1))
        ok = shapely.covers(poly, lines)
        for q in pinches:
            at_end = (pts[i] == q).all(axis=1) | (pts[j] == q).all(axis=1)
            ok &= at_end | ~shapely.intersects(lines, shapely.Point(q))
        adj: dict[int, list[tuple[int, float]]] = {}
        for a, b in zip(i[ok], j[ok], strict=True):
            wa = wedge_fn[a](pts[b] - pts[a]) if a in wedge_fn else None
            wb = wedge_fn[b](pts[a] - pts[b]) if b in wedge_fn else None
            x, y = nodes_of[a].get(wa), nodes_of[b].get(wb)
            if x is None or y is None:
                continue
            w = math.dist(pts[a], pts[b])
            adj.setdefault(x, []).append((y, w))
            adj.setdefault(y, []).append((x, w))
        (si,), (gi,) = (np.flatnonzero((pts == q).all(axis=1)) for q in (s, g))
        goal = set(nodes_of[gi].values())
        dist = {n: 0.0 for n in nodes_of[si].values()}
        heap = [(0.0, n) for n in dist]
        while heap:
            d, x = heapq.heappop(heap)
            if x in goal:
                best = min(best, d)
                break
            if d > dist[x]:
                continue
            for y, w in adj.get(x, []):
                if d + w < dist.get(y, math.inf):
                    dist[y] = d + w
                    heapq.heappush(heap, (d + w, y))
    return best


@st.composite
def _vertex_edge_or_free_point(draw: st.DrawFn, polys: list[Polygon]) -> tuple[float, float]:
    """A ring vertex, an edge midpoint or any free point: the oracle must be exact on all."""
    poly = draw(st.sampled_from(polys))
    ring = np.asarray(draw(st.sampled_from([poly.exterior, *poly.interiors])).coords)[:, :2]
    k = draw(st.integers(0, len(ring) - 2))
    where = draw(st.sampled_from(["vertex", "midpoint", "free"]))
    if where == "free":
        return draw(free_points(polys))
    q = ring[k] if where == "vertex" else (ring[k] + ring[k + 1]) / 2
    return float(q[0]), float(q[1])


@SETTINGS
@given(
    st.one_of(
        polygon_maps().map(lambda m: m[0]),
        occupancy_grids(max_side=7).map(pixel_polygons).filter(bool),
    ),
    st.data(),
)
def test_oracle_matches_a_second_brute_force(polys, data):
    s, g = (data.draw(_vertex_edge_or_free_point(polys)) for _ in range(2))
    want = _brute_length(polys, s, g)
    got = shortest_length(polys, s, g)
    assert got == pytest.approx(want, rel=1e-9) or (math.isinf(got) and math.isinf(want))


# The map the triangle-inequality check above once failed on (the oracle was right, the check
# was wrong): a notch [0, 2] x [0.5, 1.5] is bitten out of the left wall, hole 1 (a sliver)
# touches the wall at the pinch (0, 2.25) and the square hole 2 at the pinch (2, 2), so the
# only way from the bottom strip up past the holes is round hole 2's east side.
NOTCH = shapely.from_wkt(
    "POLYGON ((0 8, 8 8, 8 0, 0 0, 0 0.5, 2 0.5, 2 1.5, 0 1.5, 0 2.25, 0 8), "
    "(2 2, 1.5 2.75, 1.25 2.5, 0 2.25, 2 2), (3 2, 3 3, 2 3, 2 2, 3 2))"
)
BOX = WORLD.difference(shapely.box(4, 2, 6, 8))
_h = math.hypot

# (map, start, goal, length by hand) with starts and goals on convex corners, reflex corners,
# edge midpoints and pinch points. Each length is that of the polyline through the corners
# named, which is taut and stays in the closed free space (many segments run along edges).
ON_BOUNDARY = [
    # convex corner to the wall above both pinches: round the notch corner (2, 0.5) and hole
    # 2's corners (3, 2), (3, 3), then along y = 3 (hole 2's top edge, above hole 1)
    (NOTCH, (0, 0), (0, 3), _h(2, 0.5) + _h(1, 1.5) + 1 + 3),
    (NOTCH, (0, 0), (0, 0.5), 0.5),  # up the wall to the next corner
    (NOTCH, (0, 0.5), (0, 1.5), 2 + 1 + 2),  # along the notch's three edges
    (NOTCH, (0, 0), (0, 1.5), _h(2, 0.5) + 1 + 2),  # round (2, 0.5), then along notch edges
    (NOTCH, (2, 0.5), (0, 3), _h(1, 1.5) + 1 + 3),  # from the reflex notch corner
    (NOTCH, (2, 1), (0, 3), _h(1, 1) + 1 + 3),  # from the notch's east edge midpoint
    (NOTCH, (1, 0.5), (0, 0.25), _h(1, 0.25)),  # edge midpoint to edge midpoint, in the strip
    # pinch points, reached through the wedge on the start's side
    (NOTCH, (0, 0), (0, 2.25), _h(2, 0.5) + 1 + _h(2, 0.75)),  # round (2, 1.5), under hole 1
    (NOTCH, (0, 3), (0, 2.25), 0.75),  # down the wall
    (NOTCH, (0, 0), (2, 2), _h(2, 0.5) + 1.5),  # round (2, 0.5), up the line x = 2
    (NOTCH, (0, 3), (2, 2), _h(1.5, 0.25) + _h(0.5, 0.75)),  # over hole 1's corner (1.5, 2.75)
    # convex corner to convex corner: tangent to (6, 2) or, just as long, to (4, 8)
    (BOX, (0, 0), (10, 10), _h(6, 2) + _h(4, 8)),
    (BOX, (4, 2), (6, 8), 2 + 6),  # reflex corner to the opposite one, along the box
    (BOX, (4, 2), (6, 2), 2),  # along one edge
    (BOX, (4, 5), (6, 5), 3 + 2 + 3),  # edge midpoints on opposite sides of the box
    (BOX, (5, 0), (5, 10), 2 * _h(1, 2) + 6),  # border midpoints, round (4, 2) and (4, 8)
    # round (5, 2) and (8, 5), off the pinch (5, 5) on the diagonal
    (PINCHED, (0, 0), (10, 10), 2 * _h(5, 2) + _h(3, 3)),
    # edge midpoints in opposite wedges of the pinch: round box 1 by (2, 5), (2, 2), (5, 2)
    (PINCHED, (3.5, 5), (6.5, 5), 1.5 + 3 + 3 + _h(1.5, 3)),
    (PINCHED, (4, 6), (5, 5), _h(1, 1)),  # into the pinch from either wedge
    (PINCHED, (6, 4), (5, 5), _h(1, 1)),
]


@pytest.mark.parametrize("free, s, g, expected", ON_BOUNDARY)
def test_starts_and_goals_on_the_boundary(free, s, g, expected):
    for prune in (True, False):
        got = shortest_lengths([free], s, [g], prune=prune)[0]
        assert got == pytest.approx(expected, rel=1e-12)
    assert shortest_length([free], g, s) == pytest.approx(expected, rel=1e-12)
    length, path = shortest_path([free], s, g)
    assert path_is_valid([free], path)
    assert path_length(path) == pytest.approx(expected, rel=1e-12)
    assert _brute_length([free], s, g) == pytest.approx(expected, rel=1e-12)


def test_no_triangle_inequality_through_a_pinch_point():
    """The falsifying example of the random check: the midpoint (2, 2) is the pinch between
    NOTCH's holes, reached from below and left upwards, so s -> m -> g is no path."""
    s, m, g = (0.0, 0.0), (2.0, 2.0), (0.0, 3.0)
    direct = shortest_length([NOTCH], s, g)
    assert direct == pytest.approx(_h(2, 0.5) + _h(1, 1.5) + 1 + 3, rel=1e-12)
    _, to_m = shortest_path([NOTCH], s, m)
    _, from_m = shortest_path([NOTCH], m, g)
    assert path_length(to_m) + path_length(from_m) < direct
    assert not path_is_valid([NOTCH], [*to_m, *from_m[1:]])
    # nor is the cut from the notch corner (2, 1.5) straight to the goal: it crosses hole 1
    assert not path_is_valid([NOTCH], [s, (2, 0.5), (2, 1.5), g])
    assert (_pinch_points(NOTCH) == m).all(axis=1).any()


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
    """Points of the image with many lattice and grid-line coordinates (the hard cases).

    The others are multiples of 2^-20: shapely (GEOS) rounds the points where segments meet to
    doubles, so a segment that a coordinate like 1e-250 tilts a sliver of that size into a
    pixel would touch it for shapely and cross it for the exact raster walk. On this grid (at
    most 2^24 steps across the image) the determinants of every crossing are exact in doubles,
    so the two methods must agree."""
    coord = st.one_of(
        st.integers(0, 4 * 16).map(lambda k: k / 4),
        st.floats(0, 16, allow_nan=False).map(lambda v: round(v * 2**20) / 2**20),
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
