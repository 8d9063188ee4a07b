"""The convex dissection's invariants, on random obstacle maps, pinch grids and real maps."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import shapely
from data_paths import MAPS, data_file
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdt_cli.errors import CdtError
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import METHODS, dissect
from cdt_cli.mesh.topology import Topology


def _turns(xy: np.ndarray) -> np.ndarray:
    """Cross product at each vertex of a closed polygon, relative to the edge lengths."""
    a = xy - np.roll(xy, 1, axis=0)
    b = np.roll(xy, -1, axis=0) - xy
    z = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return z / (np.hypot(*a.T) * np.hypot(*b.T))


def _area(xy: np.ndarray) -> float:
    return 0.5 * float(
        np.dot(xy[:, 0], np.roll(xy[:, 1], -1)) - np.dot(np.roll(xy[:, 0], -1), xy[:, 1])
    )


def _wedge_holds(t: Topology, nxt: np.ndarray, prv: np.ndarray, c: int, d: np.ndarray) -> bool:
    """Whether direction d leaves corner c strictly into its free-space wedge."""
    p = t.corners[c]
    e1, e2 = t.corners[nxt[c]] - p, t.corners[prv[c]] - p
    s1 = e1[0] * d[1] - e1[1] * d[0] > 0
    s2 = d[0] * e2[1] - d[1] * e2[0] > 0
    return bool((s1 or s2) if t.corner_reflex[c] else (s1 and s2))


def _exact_turns(xy: np.ndarray) -> np.ndarray:
    """Sign of the turn at each vertex of a closed ring, exactly on the floats (rationals)."""
    prv, nxt = np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0)
    out = []
    for (ax, ay), (bx, by), (cx, cy) in zip(prv.tolist(), xy.tolist(), nxt.tolist(), strict=True):
        a, b, c = (
            (Fraction(ax), Fraction(ay)),
            (Fraction(bx), Fraction(by)),
            (Fraction(cx), Fraction(cy)),
        )
        z = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        out.append((z > 0) - (z < 0))
    return np.array(out)


def check_topology(t: Topology, polygons: list[shapely.Polygon]) -> None:
    """Every property the planner relies on."""
    free = shapely.union_all(polygons)
    n_corners = len(t.corners)
    # Boundary corners come first; the rest are Steiner points of the fan rings
    # (mesh/fans.py): strictly inside the free space, never reflex.
    n_ring = len(t.ring_corners)
    steiner = t.corners[n_ring:]
    assert not t.corner_reflex[n_ring:].any()
    assert shapely.contains_xy(free, steiner[:, 0], steiner[:, 1]).all()
    assert (shapely.distance(free.boundary, shapely.points(steiner)) > 0).all()
    # Rings: CSR over all corners, exterior CCW, holes CW, no collinear corner.
    nxt = np.empty(n_corners, dtype=np.int64)
    prv = np.empty(n_corners, dtype=np.int64)
    for j in range(len(t.ring_ptr) - 1):
        ring = t.ring(j)
        nxt[ring], prv[ring] = np.roll(ring, -1), np.roll(ring, 1)
        assert (_area(t.corners[ring]) < 0) == bool(t.ring_is_hole[j])
        turns = _exact_turns(t.corners[ring])
        # A flat wedge is only left where free space touches itself (see docs/dissection.md).
        flat = ring[turns == 0]
        assert all(np.sum(np.all(t.corners == t.corners[c], axis=1)) > 1 for c in flat)
        np.testing.assert_array_equal(t.corner_reflex[ring], turns < 0)
    assert np.array_equal(np.sort(t.ring_corners), np.arange(n_ring))

    # Cells: convex, counter-clockwise, made of corners each used on its own side.
    wall_edges = set()
    total = 0.0
    for i in range(t.n_cells):
        ids = t.cell(i)
        xy = t.corners[ids]
        assert len(ids) >= 3
        area = _area(xy)
        assert area > 0
        assert np.all(_turns(xy) >= -1e-9), f"cell {i} is not convex"
        total += area
        centre = xy.mean(axis=0)
        for c in ids[ids < n_ring]:
            assert _wedge_holds(t, nxt, prv, int(c), centre - t.corners[c])
        for k in range(t.cell_ptr[i], t.cell_ptr[i + 1]):
            a = t.cell_corners[k]
            b = t.cell_corners[k + 1 if k + 1 < t.cell_ptr[i + 1] else t.cell_ptr[i]]
            e = t.cell_edge_cutline[k]
            if e < 0:
                assert nxt[a] == b, "a wall edge that is not a boundary edge"
                wall_edges.add(int(a))
            else:
                side = 0 if t.cutline_cells[e, 0] == i else 1
                assert t.cutline_cells[e, side] == i
                assert (a, b) == tuple(t.cutlines[e] if side == 0 else t.cutlines[e, ::-1])
    assert wall_edges == set(range(n_ring)), "every boundary edge is a wall of one cell"
    assert total == pytest.approx(free.area, rel=1e-9)
    cells = [shapely.Polygon(t.cell_polygon(i)) for i in range(t.n_cells)]
    union = shapely.union_all(cells)
    assert union.area == pytest.approx(free.area, rel=1e-9)  # with the sum: interior-disjoint
    assert shapely.symmetric_difference(union, free).area <= 1e-9 * free.area

    # Cutlines: each joins exactly two distinct cells, as an edge of both.
    counts = np.bincount(t.cell_edge_cutline[t.cell_edge_cutline >= 0], minlength=t.n_cutlines)
    assert np.all(counts == 2)
    assert np.all(t.cutline_cells[:, 0] != t.cutline_cells[:, 1])
    assert np.all(t.corner_reflex[t.cutlines] | ~t.corner_reflex[t.cutlines])  # ids are corners
    # Euler: each Steiner point adds a cutline beyond one a cell and one an independent hole
    holes = int(t.component_holes.sum())
    assert t.n_cutlines == t.n_cells - t.n_components + holes + len(steiner)
    assert np.all(np.isin(np.flatnonzero(t.corner_reflex), t.cutlines.ravel()))
    for e, (a, b) in enumerate(t.cutlines):
        assert t.cell_component[t.cutline_cells[e, 0]] == t.cell_component[t.cutline_cells[e, 1]]
        assert not np.array_equal(t.corners[a], t.corners[b])
    assert t.n_components == len(polygons)
    assert np.array_equal(np.unique(t.cell_component), np.arange(len(polygons)))


def _free_polygons(geom) -> list[shapely.Polygon]:
    parts = shapely.get_parts(geom)
    return [p for p in parts if p.geom_type == "Polygon" and p.area > 0]


@st.composite
def obstacle_maps(draw) -> list[shapely.Polygon]:
    """A rectangle minus random boxes and triangles on a coarse grid: disjoint, touching and
    corner-touching obstacles, holes touching the boundary, several components."""
    w, h = draw(st.integers(6, 24)), draw(st.integers(6, 24))
    obstacles = []
    for _ in range(draw(st.integers(0, 12))):
        x, y = draw(st.integers(-1, w)), draw(st.integers(-1, h))
        if draw(st.booleans()):
            obstacles.append(
                shapely.box(x, y, x + draw(st.integers(1, 4)), y + draw(st.integers(1, 4)))
            )
        else:
            pts = [(x, y)] + [
                (x + draw(st.integers(-3, 3)), y + draw(st.integers(-3, 3))) for _ in range(2)
            ]
            tri = shapely.Polygon(pts)
            if tri.is_valid and tri.area > 0:
                obstacles.append(tri)
    offset, scale = draw(st.sampled_from([(0.0, 1.0), (-10.05, 0.05), (1000.0, 7.0)]))
    free = shapely.box(0, 0, w, h).difference(shapely.union_all(obstacles))
    free = shapely.affinity.affine_transform(free, [scale, 0, 0, scale, offset, offset])
    return _free_polygons(free)


@st.composite
def pinch_grids(draw) -> np.ndarray:
    """Random occupancy masks: diagonal contacts make pinch points everywhere."""
    h, w = draw(st.integers(3, 18)), draw(st.integers(3, 18))
    density = draw(st.sampled_from([0.2, 0.35, 0.5]))
    seed = draw(st.integers(0, 2**32 - 1))
    return np.random.default_rng(seed).random((h, w)) < density


SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("method", METHODS)
@SETTINGS
@given(polys=obstacle_maps())
def test_random_obstacle_maps(method, polys):
    if not polys:
        return
    t = dissect(polys, (0.0, 0.0, 1.0, 1.0), method)
    check_topology(t, polys)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("simplify", [0.0, 1.0])
@SETTINGS
@given(occ=pinch_grids())
def test_pinch_grids(method, simplify, occ):
    polys = free_space_from_mask(occ, simplify=simplify)
    if not polys:
        return
    t = dissect(polys, (0.0, 0.0, occ.shape[1], occ.shape[0]), method)
    check_topology(t, polys)


@pytest.mark.parametrize("method", METHODS)
def test_a_corner_reflex_by_a_rounding_error_gets_its_cutline(method):
    """The corner (-9.8, -9.25) between (-9.85, -9.2) and (-9.75, -9.3), all scaled by 0.05 and
    rounded (found by the random maps above): exactly on the floats it turns right, by 1.8e-14
    rad, so it is reflex and must be cut like any reflex corner, or its cell is not convex."""
    ring = [(-9.75, -9.200000000000001), (-9.75, -9.3), (-9.8, -9.25)]
    ring.append((-9.850000000000001, -9.200000000000001))
    poly = shapely.Polygon(ring)
    ccw = np.array(poly.exterior.coords[:-1])[::-1]  # free space on the left
    turns = _exact_turns(ccw)
    corner = int(np.flatnonzero(np.all(ccw == (-9.8, -9.25), axis=1))[0])
    assert turns.tolist().count(-1) == 1 and turns[corner] == -1
    t = dissect([poly], (0.0, 0.0, 1.0, 1.0), method)
    check_topology(t, [poly])
    (c,) = np.flatnonzero(np.all(t.corners == (-9.8, -9.25), axis=1))
    assert t.corner_reflex[c] and c in t.cutlines


@pytest.mark.parametrize("method", METHODS)
def test_pinch_corners_are_split_per_wedge(method):
    """Two holes meeting at a corner and a hole touching the shell's edge: no path through."""
    holes = [
        [(2, 2), (4, 2), (4, 4), (2, 4)],
        [(4, 4), (6, 4), (6, 6), (4, 6)],
        [(8, 0), (9, 1), (8, 2), (7, 1)],
    ]
    poly = shapely.Polygon([(0, 0), (10, 0), (10, 10), (0, 10)], holes)
    t = dissect([poly], (0, 0, 10, 10), method)
    check_topology(t, [poly])
    for p in [(4, 4), (8, 0)]:
        copies = np.flatnonzero(np.all(t.corners == p, axis=1))
        assert len(copies) == 2 and not t.corner_reflex[copies].any()
    # The touching pair is one obstacle; the hole on the shell is no obstacle of its own.
    assert t.component_holes.tolist() == [1]
    assert t.ring_is_hole.tolist() == [False, True]


def test_collinear_and_repeated_vertices_are_dropped():
    poly = shapely.Polygon([(0, 0), (1, 0), (2, 0), (2, 0), (2, 2), (0, 2), (0, 1)])
    t = dissect([poly], (0, 0, 2, 2))
    assert len(t.corners) == 4 and t.n_cells == 1 and t.n_cutlines == 0
    np.testing.assert_array_equal(t.bounds, [0, 0, 2, 2])


def test_clockwise_input_is_oriented():
    poly = shapely.Polygon([(0, 0), (0, 3), (3, 3), (3, 0)], [[(1, 1), (2, 1), (2, 2), (1, 2)]])
    for method in METHODS:
        check_topology(dissect([poly], (0, 0, 3, 3), method), [poly])


@pytest.mark.parametrize(
    "bad",
    [
        [shapely.Polygon()],
        [shapely.Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])],
        [shapely.Point(0, 0)],
    ],
)
def test_bad_input_is_a_user_error(bad):
    with pytest.raises(CdtError):
        dissect(bad, (0, 0, 1, 1))


def test_unknown_method_is_a_user_error():
    with pytest.raises(CdtError, match="method"):
        dissect([shapely.box(0, 0, 1, 1)], (0, 0, 1, 1), method="nope")


REAL = [
    "ros/turtlebot3/noetic_turtlebot3_navigation/map.yaml",
    "ros/lse_arena/lse_arena.yaml",
    "movingai/bgmaps/AR0500SR.map",
]


@pytest.mark.parametrize("name", REAL)
def test_real_maps(name):
    path = data_file(name)
    from cdt_cli.io.readers import read_source

    occ = read_source(path, frame="pixel").occupied
    polys = free_space_from_mask(occ, simplify=1.0)
    counts = {}
    for method in METHODS:
        t = dissect(polys, (0.0, 0.0, occ.shape[1], occ.shape[0]), method)
        check_topology(t, polys)
        counts[method] = t.n_cells
    assert min(counts.values()) > 0


@pytest.mark.parametrize(
    "path",
    [
        data_file("ros/turtlebot3/noetic_turtlebot3_navigation/map.yaml"),
        MAPS / "real" / "nav2_depot" / "depot.yaml",
    ],
    ids=lambda p: p.name,
)
def test_real_maps_in_world_metres(path):
    """World frame: y flipped and coordinates like -10.05 + k * 0.05 that do not round-trip."""
    from cdt_cli.io.readers import read_source

    src = read_source(path)
    occ = src.occupied
    polys = free_space_from_mask(occ, simplify=1.0)
    polys = list(shapely.transform(np.asarray(polys, dtype=object), src.frame.to_frame))
    for method in METHODS:
        t = dissect(polys, (0.0, 0.0, 1.0, 1.0), method)
        check_topology(t, polys)
