"""Steiner rings around long convex chains (cdt_cli/mesh/fans.py) keep every answer exact.

The rings are laid on small maps here by lowering the hull size that gets them
(``fan_chain``); on real maps only holes with hulls of FAN_CHAIN vertices or more get them.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest
import shapely
from data_paths import MAPS
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from strategies import cutline_points, fan_maps, free_points
from test_dissection import check_topology
from test_exact import check_against_oracle

import cdt_cli
from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.mesh.dissection import dissect
from cdt_cli.mesh.fans import FAN_CHAIN

LOW = 8  # hull vertices that get rings in these tests


def _ngon(n: int, cx: float, cy: float, r: float, inner: float | None = None) -> shapely.Polygon:
    t = np.arange(n) * 2 * math.pi / n
    rad = np.where(np.arange(n) % 2 == 0, r, inner if inner else r)
    return shapely.Polygon(np.column_stack([cx + rad * np.cos(t), cy + rad * np.sin(t)]))


def _free(*obstacles: shapely.Polygon, side: float = 40.0) -> list[shapely.Polygon]:
    free = shapely.difference(shapely.box(0, 0, side, side), shapely.union_all(obstacles))
    return [p for p in shapely.get_parts(free) if p.area > 0]


def _goals(polys: list[shapely.Polygon], count: int, seed: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = shapely.union_all(polys).bounds
    pts = rng.uniform((x0, y0), (x1, y1), (8 * count, 2))
    inside = shapely.contains_xy(shapely.union_all(polys), pts[:, 0], pts[:, 1])
    return [tuple(p) for p in pts[inside][:count].tolist()]


CASES = {
    "circle": [_ngon(96, 20, 20, 12)],
    "star": [_ngon(120, 20, 20, 14, 9)],
    "two circles": [_ngon(64, 12, 14, 7), _ngon(80, 27, 25, 9)],
    "circle near the edge": [_ngon(64, 20, 10, 9.5)],
}


@pytest.mark.parametrize("name", CASES)
def test_rings_are_laid_and_answers_match_the_oracle(name):
    polys = _free(*CASES[name])
    t = dissect(polys, (0, 0, 40, 40), fan_chain=LOW)
    assert len(t.corners) > len(t.ring_corners)  # the rings are there
    check_topology(t, polys)
    goals = _goals(polys, 40, seed=len(name))
    for start in [(0.5, 0.5), (39.0, 20.0)]:
        check_against_oracle(polys, (0, 0, 40, 40), start, goals, fan_chain=LOW)


@pytest.mark.parametrize("name", CASES)
def test_rings_change_no_length(name):
    """The same lengths with and without the rings (to rounding)."""
    polys = _free(*CASES[name])
    goals = np.asarray(_goals(polys, 200, seed=7))
    got = []
    for chain in (LOW, None):
        m = Map(topology=dissect(polys, (0, 0, 40, 40), fan_chain=chain), frame=Frame.identity())
        got.append(m.set_init((0.5, 1.25)).distances(goals))
    np.testing.assert_allclose(got[0], got[1], rtol=1e-12)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_fan_maps_match_the_oracle(data):
    polys, bounds = data.draw(fan_maps())
    t = dissect(polys, bounds, fan_chain=LOW)
    check_topology(t, polys)
    start = data.draw(free_points(polys))
    goals = [data.draw(free_points(polys)) for _ in range(6)]
    check_against_oracle(polys, bounds, start, goals, fan_chain=LOW)


def test_paths_do_not_turn_at_steiner_points():
    """Every waypoint but the ends is a boundary corner (a taut path bends only there)."""
    polys = _free(*CASES["star"])
    m = Map(topology=dissect(polys, (0, 0, 40, 40), fan_chain=LOW), frame=Frame.identity())
    init = m.set_init((0.5, 0.5))
    t = m.topology
    corners = set(map(tuple, t.corners[t.ring_corners].tolist()))
    for g in _goals(polys, 60, seed=3):
        path = init.get_goal(g).path
        for p in path[1:-1].tolist():
            assert tuple(p) in corners, (g, p)
        assert oracle.path_is_valid(polys, [tuple(p) for p in path])


@pytest.mark.parametrize("png", sorted(MAPS.glob("*.png")), ids=lambda p: p.name)
def test_bundled_maps_get_no_rings(png):
    """Pixel maps have no hull of FAN_CHAIN vertices: their dissection is unchanged."""
    t = cdt_cli.build_map(png).topology
    assert len(t.corners) == len(t.ring_corners), FAN_CHAIN


def test_a_start_a_hair_beside_a_fan_cutline_matches_the_oracle():
    """(0.5, 0.5) lies one ulp beside the cutline from the domain's corner (0, 0) to the
    16-gon's vertex on the diagonal: it sees through that cutline almost half a turn, which
    the window step once took for a cone of no width (55.14 against 51.03 at (30, 38))."""
    polys = _free(_ngon(16, 20, 20, 12))
    for chain in (None, LOW):
        check_against_oracle(polys, (0, 0, 40, 40), (0.5, 0.5), [(30.0, 38.0)], fan_chain=chain)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_starts_on_or_beside_cutlines_match_the_oracle(data):
    polys, bounds = data.draw(fan_maps())
    chain = data.draw(st.sampled_from([None, LOW]))
    t = dissect(polys, bounds, fan_chain=chain)
    start = data.draw(cutline_points(t))
    assume(any(p.covers(shapely.Point(start)) for p in polys))
    goals = [data.draw(free_points(polys)) for _ in range(6)]
    check_against_oracle(polys, bounds, start, goals, fan_chain=chain)
