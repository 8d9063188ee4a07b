"""SetInit's compiled kernels (planning/_setinit.pyx, _envelope.pyx) on sparsely speckled
grids, whose envelopes outgrow the pool's first buffer.

Checked against the brute-force oracle: every envelope piece, at its ends and midpoint, is a
real path (never shorter than the oracle's shortest length) and the answer there is the
oracle's; pieces tile their cutline in order; a SetInit from several starts is the pointwise
minimum of the single-start ones.
"""

from __future__ import annotations

import numpy as np
import oracle
import pytest

import cdt_cli
from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import dissect

REL = 1e-9


def grid_map(seed: int, shape: tuple[int, int] = (80, 80)):
    """A pixel-exact map of a grid with 2% of its pixels blocked at random (many small obstacles
    in the open, so many homotopy classes per cutline), the oracle's polygons of the grid's
    free pixels, and the grid."""
    grid = np.random.default_rng(seed).random(shape) < 0.02
    h, w = shape
    m = Map(
        topology=dissect(free_space_from_mask(grid, simplify=0), (0, 0, w, h)),
        frame=Frame.identity(),
    )
    return m, oracle.pixel_polygons(grid), grid


def free_corner_points(grid: np.ndarray, n: int, seed: int) -> list[tuple[float, float]]:
    """Random centres of free pixels (read off the grid, not located by the product)."""
    h, w = grid.shape
    rc = np.random.default_rng(seed).integers(0, [h, w], (50 * n, 2))
    rc = rc[~grid[rc[:, 0], rc[:, 1]]][:n]
    return [(c + 0.5, r + 0.5) for r, c in rc.tolist()]


def envelope_points(m: Map, init, every: int) -> tuple[np.ndarray, np.ndarray]:
    """Points of every ``every``-th piece (its ends and midpoint) and the envelope's value."""
    topo, a = m.topology, init.arrays
    ends = topo.corners[topo.cutlines]
    ptr, t, root, g = a["piece_ptr"], a["piece_t"], a["piece_root"], a["g"]
    xy = np.vstack([topo.corners, np.asarray(a["start"]).reshape(-1, 2)])
    cut = np.repeat(np.arange(len(topo.cutlines)), np.diff(ptr))
    pts, vals = [], []
    for k in range(0, len(root), every):
        for u in (t[k, 0], 0.5 * (t[k, 0] + t[k, 1]), t[k, 1]):
            p = ends[cut[k], 0] + u * (ends[cut[k], 1] - ends[cut[k], 0])
            pts.append(p)
            vals.append(g[root[k]] + np.hypot(*(p - xy[root[k]])))
    return np.asarray(pts), np.asarray(vals)


@pytest.mark.parametrize("seed", [0, 1])
def test_envelope_pieces_are_real_paths_and_answers_are_the_oracles(seed):
    m, polys, grid = grid_map(seed)
    start = free_corner_points(grid, 1, seed)[0]
    init = m.set_init(start)
    a = init.arrays
    n_cut = len(m.topology.cutlines)
    # the pool starts with 4 rows per cutline (+ 16) and ends holding every final piece
    assert len(a["piece_root"]) > 4 * n_cut + 16
    ptr, t = a["piece_ptr"], a["piece_t"]
    for c in range(n_cut):
        tc = t[ptr[c] : ptr[c + 1]]
        assert np.all(tc[:, 0] < tc[:, 1]) and np.all(tc[:, 0] >= 0) and np.all(tc[:, 1] <= 1)
        assert np.all(tc[1:, 0] >= tc[:-1, 1]), f"cutline {c}: pieces overlap or are unsorted"
    assert np.all(np.isfinite(a["g"][a["piece_root"]]))
    pts, vals = envelope_points(m, init, every=7)
    want = oracle.shortest_lengths(polys, start, pts)
    assert np.all(np.isfinite(want))
    assert np.all(vals >= want * (1 - REL) - 1e-9), "a piece shorter than the shortest path"
    np.testing.assert_allclose(init.distances(pts), want, rtol=REL, atol=1e-9)


def test_several_starts_give_the_minimum_of_single_starts():
    m, _, grid = grid_map(2)
    starts = free_corner_points(grid, 3, seed=5)
    goals = np.asarray(free_corner_points(grid, 300, seed=6))
    many = m.set_init_sources(starts)
    singles = np.min([m.set_init(s).distances(goals) for s in starts], axis=0)
    np.testing.assert_allclose(many.distances(goals), singles, rtol=1e-12)
    # each start's root keeps g = 0 and no parent
    n = len(m.topology.corners)
    assert np.all(many.arrays["g"][n:] == 0) and np.all(many.arrays["parent"][n:] == -1)


def _sliver_count(m: Map, init) -> int:
    """Pieces shorter than 1e-9 map units touched at both ends by pieces of roots settled
    before theirs (smaller g): the rounding slivers a later root would leave between two
    pieces that meet, which the envelope does not keep."""
    topo, a = m.topology, init.arrays
    ptr, t, root = a["piece_ptr"], a["piece_t"], a["piece_root"]
    ends = topo.corners[topo.cutlines]
    length = np.hypot(*(ends[:, 1] - ends[:, 0]).T)
    cut = np.repeat(np.arange(len(topo.cutlines)), np.diff(ptr))
    short = np.flatnonzero((t[:, 1] - t[:, 0]) * length[cut] < 1e-9)
    inner = short[(short > ptr[cut[short]]) & (short < ptr[cut[short] + 1] - 1)]
    touch = (t[inner - 1, 1] == t[inner, 0]) & (t[inner + 1, 0] == t[inner, 1])
    g = a["g"]
    later = (g[root[inner]] > g[root[inner - 1]]) & (g[root[inner]] > g[root[inner + 1]])
    return int(np.count_nonzero(touch & later))


@pytest.mark.parametrize("name", ["cluttered", "trap", "museum"])
def test_bundled_envelopes_keep_no_rounding_slivers_of_later_roots(name):
    import json
    from pathlib import Path

    maps = Path(__file__).resolve().parents[1] / "maps"
    task = json.loads((maps / "tasks.json").read_text())[name]
    m = cdt_cli.build_map(maps / task["image"])
    assert _sliver_count(m, m.set_init(tuple(task["start"]), snap=True)) == 0


def _fan_obstacle(kind: str, n: int, seed: int) -> list[tuple[float, float]]:
    """A jittered regular n-gon, a star of n vertices, or a comb of n // 4 teeth, in
    [0, 100]^2: obstacles whose dissection fans out from the domain's corners."""
    rng = np.random.default_rng(seed)
    if kind == "comb":
        pts = [(10.0, 10.0), (90.0, 10.0), (90.0, 14.0)]
        xs = np.linspace(88.0, 12.0, 2 * (n // 4))
        for k in range(0, len(xs), 2):
            top = 14.0 + rng.uniform(30, 80)
            pts += [(xs[k], 14.0), (xs[k], top), (xs[k + 1], top), (xs[k + 1], 14.0)]
        return pts + [(10.0, 14.0)]
    t = np.arange(n) * 2 * np.pi / n + rng.uniform(0, 2 * np.pi)
    r = np.full(n, 30.0) * rng.uniform(0.98, 1.02, n)
    if kind == "star":
        r[1::2] = 15.0
    return list(zip(50 + r * np.cos(t), 50 + r * np.sin(t), strict=True))


@pytest.mark.parametrize("kind", ["circle", "star", "comb"])
@pytest.mark.parametrize("seed", [0, 1])
def test_fan_envelopes_are_real_paths_and_answers_are_the_oracles(kind, seed, tmp_path):
    import json

    from shapely.geometry import Polygon, box

    ring = _fan_obstacle(kind, 48, seed)
    doc = {
        "type": "FeatureCollection",
        "features": [
            {"type": "Feature", "properties": {"role": role}, "geometry": geom}
            for role, geom in (
                ("boundary", box(0, 0, 100, 100).__geo_interface__),
                ("obstacle", Polygon(ring).__geo_interface__),
            )
        ],
    }
    (tmp_path / "fan.geojson").write_text(json.dumps(doc))
    m = cdt_cli.build_map(tmp_path / "fan.geojson")
    free = [box(0, 0, 100, 100).difference(Polygon(ring))]
    start = (1.0, 1.0)
    init = m.set_init(start)
    assert _sliver_count(m, init) == 0
    pts, vals = envelope_points(m, init, every=3)
    pts = m.to_user(pts)
    want = oracle.shortest_lengths(free, start, pts)
    assert np.all(vals >= want * (1 - REL) - 1e-9), "a piece shorter than the shortest path"
    np.testing.assert_allclose(init.distances(pts), want, rtol=REL, atol=1e-9)
    goals = np.random.default_rng(seed).uniform(0, 100, (400, 2))
    goals = goals[m.locate(goals) >= 0]
    np.testing.assert_allclose(
        init.distances(goals), oracle.shortest_lengths(free, start, goals), rtol=1e-12
    )
