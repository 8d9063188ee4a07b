"""Exact in every frame: the same map moved (UTM offsets up to 1e7), scaled (2^-20..2^20) or
georeferenced (ROS origin) gives the same answers, and no rounding carries a path through a
thin wall, past a pinch point or into an acute corner."""

from __future__ import annotations

import decimal
import json
import math
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np
import oracle
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from raster_check import path_crosses_blocked
from strategies import free_points, occupancy_grids, polygon_maps

import cdt_cli

UTM = (500_000.0, 5_000_000.0)


def moved(polys: list[shapely.Polygon], scale: float, shift) -> list[shapely.Polygon]:
    """The polygons mapped by x -> scale * x + shift, in floats (each coordinate rounded)."""
    return [shapely.transform(p, lambda xy: xy * scale + np.asarray(shift, float)) for p in polys]


def write_free(path: Path, polys: list[shapely.Polygon], scale: float, shift) -> Path:
    """A GeoJSON map of the free polygons (role "free"), mapped by x -> scale * x + shift."""
    feats = []
    for q in moved(polys, scale, shift):
        feats.append(
            {"type": "Feature", "properties": {"role": "free"}, "geometry": q.__geo_interface__}
        )
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return path


def on_grid(p) -> tuple[float, float]:
    """The point rounded to a multiple of 2^-8, so that moving it by an integer below 2^24 and
    scaling it by 2^-20..2^20 are exact (a free point may round into an obstacle: then it is
    out of free space in every frame alike)."""
    return tuple(round(v * 2**8) / 2**8 for v in p)


def map_on_grid(polys: list[shapely.Polygon]) -> list[shapely.Polygon]:
    """The map with every vertex on the 2^-8 grid (GEOS keeps it valid), so that moving it is
    exact as for points (see on_grid). Obstacles that overlap meet at vertices such as
    (2.2142857142857144, 18.553571428571427) that no such move keeps: the moved map is then
    another map, and a point 2e-16 from an edge may change sides."""
    snapped = shapely.set_precision(shapely.union_all(polys), 2**-8)
    return [p for p in shapely.get_parts(snapped) if isinstance(p, shapely.Polygon) and p.area > 0]


def move_rounds(polys: list[shapely.Polygon], scale: float, shift) -> bool:
    """Whether some vertex of the moved map is not the exact image of its original."""
    a = shapely.get_coordinates(polys)
    b = shapely.get_coordinates(moved(polys, scale, shift))
    return any(
        Fraction(w) != Fraction(v) * Fraction(scale) + shift[j]
        for row_a, row_b in zip(a.tolist(), b.tolist(), strict=True)
        for j, (v, w) in enumerate(zip(row_a, row_b, strict=True))
    )


def answers(m: cdt_cli.Map, start, goals) -> tuple[np.ndarray, list[bool]]:
    """Lengths and per-goal reachability, checking each returned path's ends and length."""
    init = m.set_init(start)
    got = init.distances(np.asarray(goals, float))
    results = init.get_goals(goals)
    for r, d in zip(results, got, strict=True):
        assert r.reachable == np.isfinite(d)
        if r.reachable:
            assert r.length == d  # batch and single: one closed form, bit for bit
            assert np.array_equal(r.path[-1], r.goal)
    return got, [r.reachable for r in results]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.data(),
    k=st.integers(-20, 20),
    shift=st.tuples(st.integers(-(10**7), 10**7), st.integers(-(10**7), 10**7)),
)
def test_moved_and_scaled_polygon_maps_give_the_same_answers(tmp_path_factory, data, k, shift):
    """Exact transforms (a power-of-two scale, an integer shift, on a map whose vertices are on
    the 2^-8 grid: every coordinate of the moved map is the exact image of the original) change
    no reachability and no length beyond
    rounding, and the original answers equal the brute-force oracle's."""
    polys = map_on_grid(data.draw(polygon_maps())[0])
    start = on_grid(data.draw(free_points(polys)))
    goals = [on_grid(data.draw(free_points(polys))) for _ in range(data.draw(st.integers(1, 5)))]
    tmp = tmp_path_factory.mktemp("frames")
    base = cdt_cli.build_map(write_free(tmp / "a.geojson", polys, 1.0, (0, 0)))
    s = 2.0**k
    moved = cdt_cli.build_map(write_free(tmp / "b.geojson", polys, s, shift))
    assert not move_rounds(polys, s, shift)
    to = lambda p: (p[0] * s + shift[0], p[1] * s + shift[1])  # noqa: E731
    if not any(q.covers(shapely.Point(start)) for q in polys):  # rounded into an obstacle:
        assert base.locate([start])[0] < 0  # so in every frame
        assert moved.locate([to(start)])[0] < 0
        return
    d0, reach0 = answers(base, start, goals)
    want = oracle.shortest_lengths(polys, start, goals)
    assert list(np.isfinite(want)) == reach0
    np.testing.assert_allclose(d0[np.isfinite(want)], want[np.isfinite(want)], rtol=1e-9)

    d1, reach1 = answers(moved, to(start), [to(g) for g in goals])
    assert reach1 == reach0
    np.testing.assert_allclose(d1[np.isfinite(d1)] / s, d0[np.isfinite(d0)], rtol=1e-12)


def exact_length(path) -> float:
    """A polyline's length from the exact squares of its segments (40 significant digits)."""
    with decimal.localcontext() as ctx:
        ctx.prec = 40
        total = decimal.Decimal(0)
        for a, b in zip(path[:-1], path[1:], strict=False):
            q = (Fraction(b[0]) - Fraction(a[0])) ** 2 + (Fraction(b[1]) - Fraction(a[1])) ** 2
            total += (decimal.Decimal(q.numerator) / q.denominator).sqrt()
        return float(total)


# Maps, scales, shifts, starts and goals the property test above drew before its maps were put
# on the grid: each move rounds a vertex where two obstacles overlap.
ROUNDED_MOVES = {
    # the start is 2e-16 from the edge (2.2142857142857144, 18.553571428571427) -> (1.75, 19.25):
    # on its free side, and on its obstacle side once x = 2.2142857142857144 / 64 - 106308 rounds
    "start-changes-side": (
        "POLYGON ((0 0, 0 33, 12 33, 12 0, 0 0), (1.75 1, 2 1, 2 2, 1 2, 1 1.25, 0.5 1.25, "
        "0.5 0.75, 1 0.75, 1.5 0.75, 1.5 0.9166666666666666, 1.75 1), (3 18.75, "
        "2.2142857142857144 18.553571428571427, 1.75 19.25, 2 18.5, 2.25 18.5, 3.5 18.5, "
        "3 18.75))",
        -6,
        (-106308, 0),
        (1.8671875, 19.07421875),
        (2.71875, 18.5),
    ),
    # the goal is exactly on the edge (2, 1.5) -> (2.5714285714285716, 1.2142857142857142), and
    # inside the obstacle once 2.5714285714285716 + 2 rounds
    "goal-on-an-edge": (
        "POLYGON ((0 12, 12 12, 12 0, 0 0, 0 0.5, 2 0.5, 2 1.5, 0 1.5, 0 12), "
        "(2.5714285714285716 1.2142857142857142, 4 1.75, 1.5 1.75, 2 1.5, "
        "2.5714285714285716 1.2142857142857142))",
        0,
        (2, 0),
        (0.0, 0.0),
        (2.5703125, 1.21484375),
    ),
    # the path turns at (2.3333333333333335, 1.3333333333333333); 1.3333333333333333 / 64 + 2048
    # rounds by 1.4e-13, and the length changes by 1.9e-12 (relative)
    "length-changes": (
        "POLYGON ((0 12, 12 12, 12 0, 0 0, 0 0.5, 2 0.5, 2 1.5, 0 1.5, 0 12), (3 1.5, "
        "2.3333333333333335 1.3333333333333333, 2.5714285714285716 1.2142857142857142, 4 1.75, "
        "3 1.5), (5 1.75, 5 2.75, 4 2.75, 4 1.75, 5 1.75))",
        -6,
        (0, 2048),
        (0.0, 0.0),
        (2.91796875, 1.48046875),
    ),
}


@pytest.mark.parametrize("case", ROUNDED_MOVES)
def test_a_move_that_rounds_the_map_is_answered_as_the_moved_map_says(tmp_path, case):
    """A move that rounds a vertex gives another map, and each map is answered exactly as its
    own coordinates say: the start and goal are free where GEOS's robust predicate says so,
    lengths equal the exact length of the oracle's path. On the grid, the move is exact and
    answers agree to 1e-12."""
    wkt, k, shift, start, goal = ROUNDED_MOVES[case]
    s = 2.0**k
    polys = [shapely.from_wkt(wkt)]
    to = lambda p: (p[0] * s + shift[0], p[1] * s + shift[1])  # noqa: E731
    assert move_rounds(polys, s, shift)
    got = []
    for frame, (scale, off) in enumerate([(1.0, (0, 0)), (s, shift)]):
        here = moved(polys, scale, off)
        a, b = (to(p) if frame else p for p in (start, goal))
        m = cdt_cli.build_map(write_free(tmp_path / f"{frame}.geojson", polys, scale, off))
        if not here[0].covers(shapely.Point(a)):
            with pytest.raises(cdt_cli.CdtError, match="inside an obstacle"):
                m.set_init(a)
            got.append(math.nan)
            continue
        r = m.set_init(a).get_goal(b)
        want, path = oracle.shortest_path(here, a, b)
        assert r.reachable == math.isfinite(want)
        assert r.reachable or not here[0].covers(shapely.Point(b))
        if r.reachable:
            assert r.length == pytest.approx(exact_length(path), rel=1e-15)
        got.append(r.length / scale)
    if case == "length-changes":  # cdt is exact on both maps: the maps differ
        assert abs(got[1] - got[0]) > 1e-12 * got[0]
    else:  # a point is free in the base map only
        assert math.isfinite(got[0]) and not math.isfinite(got[1])

    grid = map_on_grid(polys)
    assert not move_rounds(grid, s, shift)
    base = cdt_cli.build_map(write_free(tmp_path / "grid0.geojson", grid, 1.0, (0, 0)))
    far = cdt_cli.build_map(write_free(tmp_path / "grid1.geojson", grid, s, shift))
    assert (base.locate([start])[0] < 0) == (far.locate([to(start)])[0] < 0)
    if base.locate([start])[0] >= 0:
        d0, reach0 = answers(base, start, [goal])
        d1, reach1 = answers(far, to(start), [to(goal)])
        assert reach1 == reach0
        np.testing.assert_allclose(d1[np.isfinite(d1)] / s, d0[np.isfinite(d0)], rtol=1e-12)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grid=occupancy_grids(max_side=16), data=st.data())
def test_ros_world_frame_at_utm_equals_the_pixel_frame(tmp_path_factory, grid, data):
    """A raster at --simplify 0 read as a ROS map georeferenced at UTM coordinates answers like
    the same raster in pixels (lengths times the resolution), and its paths, planned in the
    pixel frame, cross no blocked pixel."""
    if grid.all() or not grid.any():  # no free space / an all-free image is refused as inverted
        return
    tmp = tmp_path_factory.mktemp("ros")
    cv2.imwrite(str(tmp / "m.png"), np.where(grid, 0, 255).astype(np.uint8))
    (tmp / "m.yaml").write_text(
        f"image: m.png\nresolution: 0.05\norigin: [{UTM[0]}, {UTM[1]}, 0.0]\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\nnegate: 0\n"
    )
    pixel = cdt_cli.build_map(tmp / "m.png", simplify=0)
    world = cdt_cli.build_map(tmp / "m.yaml", simplify=0)
    free = np.argwhere(~grid)
    pick = [free[data.draw(st.integers(0, len(free) - 1))] for _ in range(6)]
    # pixel centres and points a quarter pixel in: inside free pixels, never on a boundary
    pts = [(c + 0.5, r + 0.5) for r, c in pick[:3]] + [(c + 0.25, r + 0.75) for r, c in pick[3:]]
    start, goals = pts[0], pts[1:]
    d_px, reach_px = answers(pixel, start, goals)
    to = lambda p: tuple(world.to_user(np.asarray(p, float)).tolist())  # noqa: E731
    d_w, reach_w = answers(world, to(start), [to(g) for g in goals])
    assert reach_w == reach_px
    # a map-frame coordinate near 5e6 m is only known to its ulp (1e-9 m): each end of a path
    # may move by that much on its way into the pixel frame
    ulp = np.spacing(UTM[1])
    fin = np.isfinite(d_w)
    np.testing.assert_allclose(d_w[fin], 0.05 * d_px[fin], rtol=1e-12, atol=8 * ulp)
    for r in world.set_init(to(start)).get_goals([to(g) for g in goals]):
        if r.reachable:
            assert not path_crosses_blocked(grid, r.local_path)


def wall_with_door(shift=(0.0, 0.0), scale=1.0) -> dict:
    """A 200 x 100 box with a 2 mm wall at x = 100 from y = 0 to 90 (a door above)."""

    def ring(x0, y0, x1, y1):
        pts = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
        return [[x * scale + shift[0], y * scale + shift[1]] for x, y in pts]

    def feat(role, coords):
        return {
            "type": "Feature",
            "properties": {"role": role},
            "geometry": {"type": "Polygon", "coordinates": [coords]},
        }

    return {
        "type": "FeatureCollection",
        "features": [
            feat("boundary", ring(0, 0, 200, 100)),
            feat("obstacle", ring(100, 0, 100.002, 90)),
        ],
    }


@pytest.mark.parametrize(
    "shift,scale", [((0.0, 0.0), 1.0), (UTM, 1.0), ((0.0, 0.0), 1e-6), ((3e6, -2e6), 1e3)]
)
def test_a_thin_wall_holds_in_every_frame(tmp_path, shift, scale):
    """A goal just past the wall goes round through the door, in UTM metres as at the origin,
    at 1e-6 scale as at 1e3 (scales by powers of ten: the wall is rounded, never crossed)."""
    path = tmp_path / "wall.geojson"
    path.write_text(json.dumps(wall_with_door(shift, scale)))
    m = cdt_cli.build_map(path)
    to = lambda x, y: (x * scale + shift[0], y * scale + shift[1])  # noqa: E731
    init = m.set_init(to(90.0, 50.0))
    r = init.get_goal(to(110.0, 50.0))
    door = math.hypot(10, 40) + 0.002 + math.hypot(9.998, 40)  # over the wall's top corners
    assert r.reachable and r.length / scale == pytest.approx(door, rel=1e-9)
    # a goal 3 mm beside the wall's corner: round the corner, never through it
    near = init.get_goal(to(100.001, 90.003))
    assert near.length / scale >= math.hypot(10, 40) * (1 - 1e-12)
    inside = init.get_goal(to(100.001, 45.0))
    assert not inside.reachable and "inside an obstacle" in inside.error


def test_georeferenced_ros_map_keeps_obstacles_and_pinches(tmp_path):
    """Origin [5e5, 5e6]: a goal 4 mm inside an obstacle is refused and a room closed off by a
    pinch (two blocked pixels touching at a corner) is not reached."""
    occ = np.zeros((20, 20), bool)
    occ[:, 10] = True  # a wall ...
    occ[9, 10] = False  # ... with one free pixel
    occ[8, 11] = occ[10, 9] = True  # and a diagonal pinch around it: no passage
    occ[9, 9] = occ[9, 11] = True
    cv2.imwrite(str(tmp_path / "m.png"), np.where(occ, 0, 255).astype(np.uint8))
    (tmp_path / "m.yaml").write_text(
        f"image: m.png\nresolution: 0.05\norigin: [{UTM[0]}, {UTM[1]}, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    m = cdt_cli.build_map(tmp_path / "m.yaml", simplify=0)
    init = m.set_init(tuple(m.to_user([2.5, 2.5])))
    right = init.get_goal(tuple(m.to_user([15.5, 2.5])))
    assert not right.reachable
    # 4 mm (0.08 px) inside the wall pixel column 10
    x, y = m.to_user([10.08, 5.5])
    bad = init.get_goal((x, y))
    assert not bad.reachable and "inside an obstacle" in bad.error


def pinch_map() -> tuple[list[shapely.Polygon], tuple[float, float]]:
    """Two 10 x 10 rooms touching only at the corner (10, 10): free space pinches there."""
    return [shapely.box(0, 0, 10, 10), shapely.box(10, 10, 20, 20)], (10.0, 10.0)


@pytest.mark.parametrize("rel", [1e-12, 1e-9, 1e-6])
@pytest.mark.parametrize("shift", [(0.0, 0.0), UTM])
def test_points_beside_a_pinch_are_not_connected_through_it(tmp_path, rel, shift):
    """Start in one room a hair from the pinch, goal in the other: unreachable (the pinch
    blocks), and a goal a hair from the pinch in the start's room is reached straight."""
    polys, (px, py) = pinch_map()
    m = cdt_cli.build_map(write_free(tmp_path / "p.geojson", polys, 1.0, shift))
    # at UTM coordinates a point can only be a few ulps (1e-10 m) from the pinch
    e = max(rel * 20, 8 * float(np.spacing(max(abs(v) for v in shift))))
    to = lambda x, y: (x + shift[0], y + shift[1])  # noqa: E731
    init = m.set_init(to(px - e, py - e / 2))
    assert not init.get_goal(to(px + e, py + e)).reachable
    same = init.get_goal(to(px - e / 2, py - e))
    want = oracle.shortest_lengths(polys, (px - e, py - e / 2), [(px - e / 2, py - e)])[0]
    assert same.reachable and same.length == pytest.approx(want, rel=1e-6, abs=1e-9)


def test_acute_wedge_and_x_pinch_hold(tmp_path):
    """A 1e-4 rad wedge of free space between two obstacles, and an X of two triangles
    touching at a point: a goal 1e-4 below the X's centre is not reached through it, and a
    goal inside the wedge's tip is answered as the oracle says."""
    world = shapely.box(0, 0, 100, 100)
    x_pinch = shapely.union_all(
        [
            shapely.Polygon([(40, 60), (60, 60), (50, 50)]),
            shapely.Polygon([(40, 40), (60, 40), (50, 50)]),
        ]
    )
    t = 1e-4
    wedge = shapely.Polygon([(10, 90), (90, 90 + 80 * t), (90, 99), (10, 99)])
    free = world.difference(x_pinch).difference(
        shapely.Polygon([(10, 90), (90, 90 - 80 * t), (90, 80), (10, 80)])
    )
    free = free.difference(wedge)
    polys = [p for p in shapely.get_parts(free) if p.area > 0]
    m = cdt_cli.build_map(write_free(tmp_path / "w.geojson", polys, 1.0, UTM))
    to = lambda x, y: (x + UTM[0], y + UTM[1])  # noqa: E731
    start = (50.0, 70.0)  # above the X
    goals = [(50.0, 50.0 - 1e-4), (50.0, 30.0), (80.0, 90.0), (5.0, 95.0)]
    init = m.set_init(to(*start))
    got = np.array([init.get_goal(to(*g)).length for g in goals])
    want = oracle.shortest_lengths(polys, start, goals)
    assert np.array_equal(np.isfinite(got), np.isfinite(want))
    np.testing.assert_allclose(got[np.isfinite(want)], want[np.isfinite(want)], rtol=1e-9)
    assert got[0] > 10  # below the X's centre: round a triangle, not through the point


def test_needle_obstacle_at_utm_builds_and_answers(tmp_path):
    """A 100 m box at UTM coordinates with one needle-shaped obstacle builds and is exact."""
    needle = shapely.Polygon([(20, 50), (80, 50.0005), (80, 49.9995)])
    free = shapely.box(0, 0, 100, 100).difference(needle)
    polys = [p for p in shapely.get_parts(free) if p.area > 0]
    m = cdt_cli.build_map(write_free(tmp_path / "n.geojson", polys, 1.0, UTM))
    init = m.set_init((UTM[0] + 50, UTM[1] + 40))
    r = init.get_goal((UTM[0] + 50, UTM[1] + 60))
    want = oracle.shortest_lengths(polys, (50, 40), [(50, 60)])[0]
    assert r.length == pytest.approx(want, rel=1e-9)


def test_a_ray_grazing_a_corner_at_utm_turns_at_the_corner(tmp_path):
    """At UTM coordinates the start is only known to 4e-9 px, so the straight segment to the
    goal grazes the blocked pixel at the corner (11, 2) by a rounding error: the path must turn
    at that corner, not at the end of the start's visible interval a rounding error beside it
    (found by the property test above)."""
    occ = np.array(
        [
            [1, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0, 0],
            [0, 1, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0],
            [1, 0, 1, 0, 1, 0, 1, 0, 0, 0, 0, 1],
            [0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0],
        ],
        bool,
    )
    cv2.imwrite(str(tmp_path / "m.png"), np.where(occ, 0, 255).astype(np.uint8))
    (tmp_path / "m.yaml").write_text(
        f"image: m.png\nresolution: 0.05\norigin: [{UTM[0]}, {UTM[1]}, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    m = cdt_cli.build_map(tmp_path / "m.yaml", simplify=0)
    init = m.set_init(tuple(m.to_user([11.5, 1.5]).tolist()))
    r = init.get_goal(tuple(m.to_user([9.25, 3.75]).tolist()))
    assert r.reachable and not path_crosses_blocked(occ, r.local_path)
    assert r.length == pytest.approx(0.05 * math.hypot(2.25, 2.25), rel=1e-8)


@pytest.mark.parametrize("offset", [1e-144, 1e-20, 1e-10])
def test_a_start_a_hair_from_a_corner_sees_past_it(offset):
    """A start this close to a cell's corner lies in one cell only (exactly), and its root is
    still found strictly on one side of the next cell's cutline (found by the random maps of
    test_exact): the goal straight above is reached in a straight line."""
    from cdt_cli.api import Map
    from cdt_cli.geometry.frame import Frame
    from cdt_cli.mesh.dissection import dissect

    poly = shapely.Polygon(
        [(0, 0), (0, 8), (8, 8), (8, 0)], [[(3, 1.5), (1, 1.5), (1, 0.5), (3, 0.5)]]
    )
    m = Map(topology=dissect([poly], (0, 0, 8, 8)), frame=Frame.identity("geojson"))
    r = m.set_init((offset, 0.0)).get_goal((0.0, 1.0))
    want = oracle.shortest_lengths([poly], (offset, 0.0), [(0.0, 1.0)])[0]
    assert r.length == pytest.approx(want, rel=1e-12)
