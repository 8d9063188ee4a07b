"""Speckle maps (random blocked pixels, a noisy SLAM scan's stand-in) dissect into valid,
conservative cells, and small ones are planned exactly (against the brute-force oracle)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_dissection import _exact_turns, check_topology
from test_exact import check_against_oracle

from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.mesh.dissection import METHODS, dissect

SEEDS = st.integers(0, 2**32 - 1)
DENSITIES = st.floats(0.1, 0.4)


def speckle(seed: int, n: int, density: float) -> np.ndarray:
    """Blocked mask: each pixel blocked with probability ``density``."""
    return np.random.default_rng(seed).random((n, n)) < density


def blocked_region(mask: np.ndarray) -> shapely.Geometry:
    """The blocked pixel squares and the outside of the map (within a margin), as one area."""
    h, w = mask.shape
    rows, cols = np.nonzero(mask)
    pixels = shapely.box(cols, rows, cols + 1, rows + 1)
    outside = shapely.box(-1, -1, w + 1, h + 1).difference(shapely.box(0, 0, w, h))
    return shapely.union_all([*pixels, outside])


@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    seed=SEEDS,
    n=st.integers(40, 80),
    density=DENSITIES,
    simplify=st.sampled_from([0.0, 1.0]),
    method=st.sampled_from(METHODS),
)
def test_speckle_dissections_are_valid_and_conservative(seed, n, density, simplify, method):
    mask = speckle(seed, n, density)
    polys = free_space_from_mask(mask, simplify=simplify)
    t = dissect(polys, (0.0, 0.0, float(n), float(n)), method)
    # convex and counter-clockwise (exactly), interior-disjoint, covering the free polygons
    check_topology(t, polys)
    cells = [t.cell_polygon(i) for i in range(t.n_cells)]
    for i, xy in enumerate(cells):
        assert np.all(_exact_turns(xy) >= 0), f"cell {i} is not convex"
    shapes = np.array([shapely.Polygon(xy) for xy in cells], dtype=object)
    assert shapely.area(shapes).sum() == pytest.approx(sum(p.area for p in polys), rel=1e-12)
    # conservative: no cell reaches into a blocked pixel or out of the map
    inside = shapely.intersection(shapes, blocked_region(mask))
    assert shapely.area(inside).max() == 0.0


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    seed=SEEDS,
    n=st.integers(8, 16),
    density=DENSITIES,
    simplify=st.sampled_from([0.0, 1.0]),
    picks=st.lists(st.integers(0, 2**16), min_size=2, max_size=6),
)
def test_small_speckle_maps_match_the_oracle(seed, n, density, simplify, picks):
    mask = speckle(seed, n, density)
    polys = free_space_from_mask(mask, simplify=simplify)
    if not polys:
        return
    # start and goals at free pixel centres and grid corners that the free polygons cover
    ys, xs = np.mgrid[0 : 2 * n + 1, 0 : 2 * n + 1] / 2
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    free = pts[shapely.covers(shapely.union_all(polys), shapely.points(pts))]
    if len(free) < 2:
        return
    chosen = [tuple(map(float, free[k % len(free)])) for k in picks]
    check_against_oracle(polys, (0.0, 0.0, float(n), float(n)), chosen[0], chosen[1:])
