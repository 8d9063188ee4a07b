"""Steiner rings around long convex chains (cdt_cli/mesh/fans.py) keep every answer exact.

The rings are laid on small maps here by lowering the hull size that gets them
(``fan_chain``); on real maps only holes with hulls of FAN_CHAIN vertices or more get them.
"""

from __future__ import annotations

import json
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
from test_homotopy_exact import check_round_trip

import cdt_cli
from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.mesh.dissection import dissect
from cdt_cli.mesh.fans import FAN_CHAIN
from cdt_cli.planning.homotopy import graph_of, reduce_walk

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
    assert t.has_steiner  # the rings are there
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
    assert not t.has_steiner, FAN_CHAIN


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


# A start 4e-16 off a cutline (inside one cell, on the other's side by rounding alone), beside
# a star of fan_chain rings: SetInit's propagation came back across that cutline into the
# start's own cell, with a window the margins let through, and wrote it first; the start's
# real window through the same interval was then pruned as no better, and the goal beyond was
# answered 1 % long (10.7528 against the oracle's 10.6474).
STAR_HOLE = [
    (8.589194160642272, 14.075968174607418),
    (9.532379440482199, 14.401837210368098),
    (8.550654809201452, 14.222935424711835),
    (9.380334910609776, 14.777390138733992),
    (8.47609697585433, 14.355320407618946),
    (9.138002296130349, 15.102093765181078),
    (8.37039750890317, 14.464463785333646),
    (8.821232639737238, 15.354709136560006),
    (8.24047023943465, 14.543226459622849),
    (8.450745931425276, 15.518712612231989),
    (8.094813745734633, 14.586456542386477),
    (8.050775808269586, 15.58337667992917),
    (7.94295545895455, 14.59132634206929),
    (7.647484425586374, 15.54447164527057),
    (7.794828471230001, 14.557517323740091),
    (7.267251183187309, 15.404542297230151),
    (7.66012180940328, 14.487240944548827),
    (6.934947241611939, 15.172741452792955),
    (7.547646673123584, 14.385094001708637),
    (6.672308692704052, 14.864231268688957),
    (7.464760091864377, 14.25775795473099),
    (6.496514795890173, 14.49919148056811),
    (7.416883699610274, 14.113561889328828),
    (6.4190642781147025, 14.1014994409638),
    (7.407149104293014, 13.961937709638574),
    (6.445023198960732, 13.697168295123124),
    (7.436193048458815, 13.812803194786959),
    (6.572693578305004, 13.312645454050696),
    (7.50211575976402, 13.67591327424164),
    (6.79372446166289, 12.9730826621103),
    (7.600605215604477, 13.560221955202643),
    (7.093658158408745, 12.700690814536461),
    (7.72521919369524, 13.473296638538693),
    (7.452875923280001, 12.513287136693087),
    (7.867806659594891, 13.420823133023536),
    (7.8478812238788, 12.423129754481891),
    (8.019040928101095, 13.406233745026562),
    (8.252836655292356, 12.436115886969395),
    (8.169029724284478, 13.430482770413004),
    (8.641253971825734, 12.551396107672401),
    (8.307962239901464, 13.491984073789997),
    (8.987726690408458, 12.761429905776946),
    (8.42675086104888, 13.586714838057095),
    (9.26959193561155, 13.052478913016143),
    (8.517625591478666, 13.708478697974753),
    (9.468412824537205, 13.405505534101772),
    (8.574642290180824, 13.849311046111962),
    (9.57118442837939, 13.797418201046883),
    (9.584190611400329, 14.0),
]


def test_a_start_a_rounding_off_a_cutline_keeps_its_window_across_it():
    polys = [shapely.Polygon([(0, 0), (0, 23), (26, 23), (26, 0)], [STAR_HOLE])]
    start = (9.763276019991212, 13.9792794098983)
    goals = [(0.0, 14.375), (0.0, 2.875), (0.0, 0.0)]
    check_against_oracle(polys, (0.0, 0.0, 26.0, 23.0), start, goals, fan_chain=LOW)
    m = Map(topology=dissect(polys, (0.0, 0.0, 26.0, 23.0), fan_chain=LOW), frame=Frame.identity())
    init = m.set_init(start)
    for g in goals:  # the point-to-point search answers it as SetInit does
        assert m.path(start, g).length == init.get_goal(g).length


# A start 3.8e-16 off the cutline from the domain's corner (28, 43) to a Steiner point of a
# ring, 0.03 from that point: it sees through the cutline almost half a turn. The cone's edge
# to the Steiner point, 0.03 long, is rounded by 6e-14 of its length, so the rounded cross
# product of the two edges, outside the band where the exact side decides, had the wrong sign:
# the cone was taken the wrong way round and nothing was seen through it. The goal (0, 0) was
# answered 24.023 by SetInit and 26.598 by the search, against 23.256.
CIRCLE_HOLE = [
    (13.697003292671024, 12.955783700730114),
    (12.753282010727304, 14.699627890375233),
    (11.294468868151665, 16.042559992456766),
    (9.478648904760334, 16.83905247597563),
    (7.502594388936504, 17.0027930214883),
    (5.580441489114675, 16.516037800192134),
    (3.9204852972657926, 15.431534293100022),
    (2.7026078236508173, 13.866805283011136),
    (2.058784989851996, 11.991413437440777),
    (2.058784989851995, 10.008586562559225),
    (2.7026078236508155, 8.133194716988868),
    (3.920485297265791, 6.568465706899978),
    (5.580441489114678, 5.483962199807865),
    (7.502594388936501, 4.9972069785116995),
    (9.478648904760332, 5.160947524024368),
    (11.294468868151663, 5.957440007543233),
    (12.753282010727304, 7.300372109624771),
    (13.697003292671024, 9.044216299269884),
    (14.023365869739782, 11.0),
]


def test_a_start_a_rounding_off_a_cutline_near_its_end_sees_through_it():
    polys = [shapely.Polygon([(0, 0), (0, 43), (28, 43), (28, 0)], [CIRCLE_HOLE])]
    bounds, start = (0.0, 0.0, 28.0, 43.0), (13.80238671225155, 15.532612230728482)
    goals = [(0.0, 0.0), (0.0, 5.375), (27.0, 1.0), (1.0, 42.0)]
    for chain in (None, LOW):
        check_against_oracle(polys, bounds, start, goals, fan_chain=chain)
    m = Map(topology=dissect(polys, bounds, fan_chain=LOW), frame=Frame.identity())
    init = m.set_init(start)
    for g in goals:  # the point-to-point search shares the cone: it answers as SetInit does
        assert m.path(start, g).length == init.get_goal(g).length


def _ring_map(name: str, chain: int | None = LOW) -> Map:
    polys = _free(*CASES[name])
    return Map(topology=dissect(polys, (0, 0, 40, 40), fan_chain=chain), frame=Frame.identity())


def _loop_round_a_steiner_point(m: Map, walk: list[int]) -> list[int]:
    """``walk`` with a full turn round a Steiner point of one of its cells inserted: the
    same class, and a reduced walk of another one of the cell graph."""
    t, graph = m.topology, graph_of(m)
    n_ring = len(t.ring_corners)
    for i, cell in enumerate(walk):
        corners = t.cell_corners[t.cell_ptr[cell] : t.cell_ptr[cell + 1]]
        for c in corners[corners >= n_ring].tolist():
            p = tuple(t.corners[c].tolist())
            star = {int(k) for k in np.flatnonzero(np.diff(t.cell_ptr) > 0) if c in t.cell(k)}
            loop = [cell]
            while len(loop) == 1 or loop[-1] != cell:  # round p: each next across a p cutline
                nxt = [
                    nb
                    for nb, gate in graph.portals[loop[-1]].items()
                    if nb in star and p in gate and (len(loop) < 2 or nb != loop[-2])
                ]
                loop.append(nxt[0])
            looped = [*walk[:i], *loop, *walk[i + 1 :]]
            if reduce_walk(looped) != reduce_walk(walk):
                return looped
    raise AssertionError("no Steiner point on the walk")


@pytest.mark.parametrize("name", CASES)
def test_a_turn_round_a_steiner_point_is_the_same_class(name):
    """A walk once round a Steiner point is contractible: its class's shortest path is the
    optimum's (the funnel of that walk alone bends round the point)."""
    m = _ring_map(name)
    init = m.set_init((0.5, 1.25))
    for g in _goals(_free(*CASES[name]), 6, seed=5):
        best = init.get_goal(g)
        looped = _loop_round_a_steiner_point(m, init.encoding(best))
        got = m.shortest_in_class(init.start, g, looped)
        assert got.length == pytest.approx(best.length, rel=1e-9), (g, looped)
        assert got.encoding == reduce_walk(looped)


@pytest.mark.parametrize("name", CASES)
def test_alternatives_with_rings_are_those_without(name):
    """The K shortest classes are the same with the rings as without them (to rounding), each
    encoded in the ring map's own cells, and each encoding gives its path back."""
    polys = _free(*CASES[name])
    rings, plain = _ring_map(name), _ring_map(name, None)
    start = (0.5, 1.25)
    inits = rings.set_init(start), plain.set_init(start)
    for g in _goals(polys, 4, seed=9):
        got, want = (init.alternatives(g, 4) for init in inits)
        np.testing.assert_allclose([a.length for a in got], [a.length for a in want], rtol=1e-9)
        for a in got:
            assert oracle.path_is_valid(polys, [tuple(p) for p in a.path])
            back = rings.shortest_in_class(start, g, a.encoding)
            assert back.length == pytest.approx(a.length, rel=1e-12)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_every_answered_goal_round_trips_through_its_encoding_with_rings(data):
    polys, bounds = data.draw(fan_maps())
    m = Map(topology=dissect(polys, bounds, fan_chain=LOW), frame=Frame.identity())
    goals = [data.draw(free_points(polys)) for _ in range(4)]
    check_round_trip(m.set_init(data.draw(free_points(polys))), goals)


def test_build_map_counts_the_map_s_vertices_and_the_steiner_points_apart(tmp_path):
    # a 200-gon gets rings (128 hull vertices or more): the summary's vertices stay the map's
    n = 200
    coords = _ngon(n, 20, 20, 12).exterior.coords[:]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {"role": role}, "geometry": {
                "type": "Polygon", "coordinates": [[list(map(float, p)) for p in ring]]}}
            for role, ring in (("boundary", shapely.box(0, 0, 40, 40).exterior.coords[:]),
                               ("obstacle", coords))
        ],
    }  # fmt: skip
    src = tmp_path / "pond.geojson"
    src.write_text(json.dumps(doc))
    m = cdt_cli.build_map(src)
    s = m.meta["summary"]
    assert m.topology.has_steiner
    assert s["vertices"] == n + 4
    assert s["steiner_points"] == len(m.topology.corners) - (n + 4) > 0
