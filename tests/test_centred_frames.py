"""GeoJSON maps centred on 0, straddling an axis, at UTM and at 1e-6: the local frame is exact
(``cdt_cli.build.local_frame``), so a point exactly on an edge in the user's coordinates is
free and one ulp inside an obstacle is not, and paths stay in the input's free space, all
checked with rationals on the input file's own coordinates (``exact_check``)."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import shapely
from exact_check import covers, rings_of, segment_free
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import polygon_maps

import cdt_cli


def feature(role: str, ring) -> dict:
    coords = [[float(x), float(y)] for x, y in ring]
    return {
        "type": "Feature",
        "properties": {"role": role},
        "geometry": {"type": "Polygon", "coordinates": [[*coords, coords[0]]]},
    }


def write(path: Path, features: list[dict]) -> Path:
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    return path


def square(lo: float, hi: float):
    return [(lo, lo), (hi, lo), (hi, hi), (lo, hi)]


TRIANGLE = [(0.0, 0.0), (80.0, 0.0), (80.0, 40.0)]


@pytest.fixture(scope="module")
def triangle_map(tmp_path_factory):
    path = tmp_path_factory.mktemp("tri") / "tri.geojson"
    write(path, [feature("boundary", square(-100.0, 100.0)), feature("obstacle", TRIANGLE)])
    free = shapely.Polygon(square(-100.0, 100.0), [TRIANGLE])
    return cdt_cli.build_map(path), [rings_of(free)]


def test_triangle_goal_inside_is_refused_and_on_its_edge_answered(triangle_map):
    """The issue's reproducer: start (-50, 50), a goal strictly inside the triangle (refused)
    and one exactly on its edge y = x / 2 (answered in a straight line)."""
    m, exact = triangle_map
    inside = (11.480411040767295, 5.740205520383647)
    edge = (2.984777157489942, 1.492388578744971)
    start = (-50.0, 50.0)
    assert not covers(exact, inside) and covers(exact, edge)
    assert Fraction(edge[0]) == 2 * Fraction(edge[1])  # on the edge, exactly
    assert segment_free(exact, start, edge)
    init = m.set_init(start)
    assert not init.get_goal(inside).reachable
    r = init.get_goal(edge)
    assert r.reachable and r.path.tolist() == [list(start), list(edge)]
    assert r.length == pytest.approx(math.hypot(edge[0] - start[0], edge[1] - start[1]), rel=1e-15)


def test_points_on_the_triangle_edge_are_free_and_one_ulp_inside_are_not(triangle_map):
    """200 points of the edge y = x / 2 (x = 2y is exact) and each moved one ulp in x into
    the triangle: every one decided as the rationals say."""
    m, exact = triangle_map
    ys = np.random.default_rng(3).uniform(0.0, 40.0, 200)
    on = np.column_stack([2 * ys, ys])
    inside = np.column_stack([np.nextafter(2 * ys, np.inf), ys])
    assert all(covers(exact, p) for p in on.tolist())
    assert not any(covers(exact, p) for p in inside.tolist())
    assert np.all(m.locate(on) >= 0)
    assert np.all(m.locate(inside) < 0)


def test_a_one_ulp_slit_in_a_centred_map_builds_and_is_passed(tmp_path):
    """A wall across [-600.1, 600.1]^2 with a slit one ulp wide at x = 100: the map builds and
    the path from below to above goes through the slit, turning at its four corners."""
    b, u = 600.1, math.nextafter(100.0, math.inf)
    left = [(-b, -10.0), (100.0, -10.0), (100.0, 10.0), (-b, 10.0)]
    right = [(u, -10.0), (b, -10.0), (b, 10.0), (u, 10.0)]
    path = write(
        tmp_path / "slit.geojson",
        [feature("boundary", square(-b, b)), feature("obstacle", left), feature("obstacle", right)],
    )
    free = (
        shapely.Polygon(square(-b, b))
        .difference(shapely.Polygon(left))
        .difference(shapely.Polygon(right))
    )
    exact = [rings_of(p) for p in shapely.get_parts(free)]
    m = cdt_cli.build_map(path)
    start, goal = (0.0, -100.0), (0.0, 100.0)
    r = m.set_init(start).get_goal(goal)
    assert r.reachable
    pts = r.path.tolist()
    assert all(segment_free(exact, p, q) for p, q in zip(pts, pts[1:], strict=False))
    # the shortest path: up to the slit's corner, through it, and on to the goal
    want = 2 * math.hypot(100.0, 90.0) + 20.0
    assert r.length == pytest.approx(want, rel=1e-12)
    assert {tuple(p) for p in pts[1:-1]} <= {(100.0, -10.0), (100.0, 10.0), (u, -10.0), (u, 10.0)}


PLACEMENTS = {
    # where a random map in [0, w] x [0, h] is put (each coordinate rounded once, in floats)
    "centred": lambda xy, w, h: xy - np.array([w / 2, h / 2]),
    "straddling x": lambda xy, w, h: xy - np.array([w / 3, 0.0]),
    "utm": lambda xy, w, h: xy + np.array([500_000.0, 5_000_000.0]),
    "1e-6": lambda xy, w, h: (xy - np.array([w / 2, h / 3])) * 1e-6,
}


def on_edges(rings) -> list[tuple[float, float]]:
    """Points exactly on the rings' edges, as floats: the rational points a + k/8 (b - a)
    that a float represents exactly (the vertices always do)."""
    out = []
    for ring in rings:
        for i, a in enumerate(ring):
            b = ring[(i + 1) % len(ring)]
            for k in range(8):
                p = (a[0] + Fraction(k, 8) * (b[0] - a[0]), a[1] + Fraction(k, 8) * (b[1] - a[1]))
                if all(Fraction(float(v)) == v for v in p):
                    out.append((float(p[0]), float(p[1])))
    return out


def ulp_moves(p) -> list[tuple[float, float]]:
    x, y = p
    return [
        (math.nextafter(x, math.inf), y),
        (math.nextafter(x, -math.inf), y),
        (x, math.nextafter(y, math.inf)),
        (x, math.nextafter(y, -math.inf)),
    ]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(polygon_maps(max_obstacles=4), st.sampled_from(sorted(PLACEMENTS)), st.data())
def test_edges_free_one_ulp_inside_not_and_paths_exact(tmp_path_factory, case, where, data):
    polys, (_, _, w, h) = case
    placed = [shapely.transform(p, lambda xy: PLACEMENTS[where](xy, w, h)) for p in polys]
    assume(all(p.is_valid and p.area > 0 for p in placed))
    path = tmp_path_factory.mktemp("map") / "m.geojson"
    feats = [
        {"type": "Feature", "properties": {"role": "free"}, "geometry": p.__geo_interface__}
        for p in placed
    ]
    write(path, feats)
    m = cdt_cli.build_map(path)
    exact = [rings_of(p) for p in placed]
    edge_pts = [p for rings in exact for p in on_edges(rings)]
    picked = data.draw(st.lists(st.sampled_from(edge_pts), min_size=1, max_size=6, unique=True))
    pts = [q for p in picked for q in (p, *ulp_moves(p))]
    want = [covers(exact, q) for q in pts]
    assert all(want[::5])  # the edge points themselves
    assert (m.locate(np.array(pts)) >= 0).tolist() == want
    init = m.set_init(picked[0])
    for goal in picked[1:]:
        r = init.get_goal(goal)
        if not r.reachable:
            continue
        ps = r.path.tolist()
        assert ps[0] == list(picked[0]) and ps[-1] == list(goal)
        assert all(segment_free(exact, p, q) for p, q in zip(ps, ps[1:], strict=False)), ps
        seg = math.fsum(math.dist(p, q) for p, q in zip(ps, ps[1:], strict=False))
        assert r.length == pytest.approx(seg, rel=1e-12)


def test_triangle_reproducer_exit_codes(tmp_path):
    """The same reproducer through the commands: exit 4 for the goal inside the triangle, 0
    (and the straight segment's length) for the goal on its edge."""
    from cli_run import run_cli

    geo = write(
        tmp_path / "tri.geojson",
        [feature("boundary", square(-100.0, 100.0)), feature("obstacle", TRIANGLE)],
    )
    assert run_cli("build-map", "-q", geo, "-o", tmp_path / "tri.cdtmap")[0] == 0
    init = tmp_path / "tri.cdtinit"
    assert (
        run_cli("set-init", "-q", tmp_path / "tri.cdtmap", "--start", "-50", "50", "-o", init)[0]
        == 0
    )
    code, _, _ = run_cli("get-goal", init, "--goal", "11.480411040767295", "5.740205520383647")
    assert code == 4
    code, out, _ = run_cli(
        "get-goal", init, "--goal", "2.984777157489942", "1.492388578744971", "--format", "jsonl"
    )
    assert code == 0
    want = math.hypot(2.984777157489942 + 50.0, 1.492388578744971 - 50.0)
    assert json.loads(out)["length"] == pytest.approx(want, rel=1e-15)


TRIANGLE_BEHIND = (
    "(-1e-6 6.2499999999999995e-6, -5e-7 6.2499999999999995e-6, -1.5e-6 7e-6,"
    " -1e-6 6.2499999999999995e-6)"
)
ROUNDING_CORNERS = {
    # a goal 1e-27 behind the line of edge A2 -> A1 of a triangle (in line with it in decimal,
    # not in binary): the root A2 saw it along a cutline nearly edge-on, and the closed form
    # went straight through the triangle's corner
    "behind an edge": (
        "(-5.5e-6 4.749999999999999e-6, -6e-6 5.5e-6, -6.75e-6 5.25e-6,"
        " -5.5e-6 4.749999999999999e-6)",
        (-1.5e-06, 7e-06),
        [-6e-06, 5.5e-06],
    ),
    # the start's envelope kept a sliver a rounding error long at a cutline's end corner, and
    # its entry there, a few ulps off the corner, won the tie with the corner's own candidate
    "sliver at a corner": (
        "(-5.5e-6 4.749999999999999e-6, -6e-6 5.5e-6, -6.5e-6 4.25e-6,"
        " -6.2499999999999995e-6 4.749999999999999e-6, -5.5e-6 4.749999999999999e-6)",
        (-5e-07, 6.2499999999999995e-06),
        [-6.5e-06, 4.25e-06],
    ),
}


@pytest.mark.parametrize("name", ROUNDING_CORNERS)
def test_paths_bend_at_corners_that_rounding_puts_beside_them(tmp_path, name):
    # found by CI's derandomized run of the test above; point to point answered right already
    hole, goal, corner = ROUNDING_CORNERS[name]
    free = shapely.from_wkt(
        "POLYGON ((-1.45e-5 -4e-6, -1.45e-5 8e-6, 1.45e-5 8e-6, 1.45e-5 -4e-6, -1.45e-5 -4e-6),"
        f" {hole}, {TRIANGLE_BEHIND})"
    )
    m = cdt_cli.build_map(
        write(tmp_path / "m.geojson", [
            {"type": "Feature", "properties": {"role": "free"}, "geometry": free.__geo_interface__}
        ])
    )  # fmt: skip
    exact = [rings_of(free)]
    start = (-1.45e-05, 2e-06)
    for r in (m.set_init(start).get_goal(goal), m.path(start, goal)):
        ps = r.path.tolist()
        assert all(segment_free(exact, p, q) for p, q in zip(ps, ps[1:], strict=False)), ps
        assert corner in ps
    assert m.set_init(start).get_goal(goal).path.tolist() == m.path(start, goal).path.tolist()
