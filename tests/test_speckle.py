"""Speckle rasters (the noisy SLAM map's stand-in): every free component traced exactly, and
simplification that never covers a blocked pixel nor swallows a hole.

The oracle for "exactly the free pixels" is the union of the free pixel squares (shapely boxes)
and cv2's own 4-connected component count, both independent of the tracer.
"""

from __future__ import annotations

import cv2
import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.geometry.simplify import simplify_polygons

speckle = st.builds(
    lambda seed, n, m, density: np.random.default_rng(seed).random((n, m)) < density,
    st.integers(0, 2**32 - 1),
    st.integers(1, 40),
    st.integers(1, 40),
    st.floats(0.1, 0.4),
)


def _squares(mask: np.ndarray) -> shapely.Geometry:
    """Union of the pixel squares where ``mask`` is True (pixel frame)."""
    rows, cols = np.nonzero(mask)
    return shapely.union_all(shapely.box(cols, rows, cols + 1, rows + 1))


@settings(max_examples=60, deadline=None)
@given(speckle)
def test_speckle_traces_exactly_the_free_pixels(blocked):
    polys = free_space_from_mask(blocked, simplify=0)
    assert np.all(shapely.is_valid(polys))
    free = ~blocked
    n_free = int(free.sum())
    n_comp = cv2.connectedComponents(free.view(np.uint8), connectivity=4)[0] - 1
    assert len(polys) == n_comp
    assert sum(p.area for p in polys) == n_free  # interior-disjoint pieces
    if n_free:
        union = shapely.union_all(polys)
        assert union.symmetric_difference(_squares(free)).area == 0
        assert union.equals(_squares(free))


@settings(max_examples=60, deadline=None)
@given(speckle)
def test_speckle_simplified_stays_conservative(blocked):
    exact = free_space_from_mask(blocked, simplify=0)
    polys = free_space_from_mask(blocked)  # the default --simplify
    assert len(polys) == len(exact)
    assert np.all(shapely.is_valid(polys))
    assert np.all(shapely.get_num_interior_rings(polys) == shapely.get_num_interior_rings(exact))
    if polys and blocked.any():
        assert shapely.union_all(polys).intersection(_squares(blocked)).area == 0
    if polys:
        assert shapely.union_all(exact).covers(shapely.union_all(polys))


def _bump(x0: int, y0: int) -> list[tuple[int, int]]:
    """A triangular bump to y0 + 10 over [x0 - 20, x0 + 20] on the line y = y0, walked +x."""
    return [(x0 - 20, y0), (x0, y0 + 10), (x0 + 20, y0)]


def _assert_hole_kept(poly: shapely.Polygon, hole: list[tuple[int, int]]) -> None:
    """Simplified at tol 11 (deeper than the notch holding ``hole``), ``poly`` stays valid,
    covered by its input, with all its holes, and free space still rings ``hole``."""
    assert poly.is_valid
    (out,) = simplify_polygons([poly], 11.0)
    assert out.is_valid
    assert len(out.interiors) == len(poly.interiors)
    assert poly.covers(out)
    assert out.contains(shapely.Polygon(hole).buffer(1.0).exterior)


def test_hole_in_a_notch_of_the_shell_is_not_swallowed():
    # The shell's bump (free space) holds a small hole; the chord across the bump at tol 11
    # would cut it off, so the polygon is simplified at a smaller tolerance instead.
    shell = [(0, 0), (400, 0), (400, 400), *reversed(_bump(200, 400)), (0, 400)]
    hole = [(198, 402), (202, 402), (202, 404), (198, 404)]
    _assert_hole_kept(shapely.Polygon(shell, [hole]), hole)


def test_hole_in_a_notch_of_another_hole_is_not_swallowed():
    # A big hole with a dent (free space reaching into it) that holds a small hole.
    big = [(100, 100), *_bump(200, 100), (300, 100), (300, 300), (100, 300)]
    small = [(198, 102), (202, 102), (202, 104), (198, 104)]
    _assert_hole_kept(
        shapely.Polygon([(0, 0), (400, 0), (400, 400), (0, 400)], [big, small]), small
    )
