"""Conservative one-sided simplification: subset, covered, within tol, valid, corridors open."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely
from data_paths import MAPS, data_file
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import occupancy_grids

from cdt_cli.errors import CdtError
from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.geometry.simplify import simplify_polygons, simplify_ring


def _n_vertices(polys) -> int:
    return int(
        np.sum(shapely.get_num_coordinates(polys))
        - np.sum(1 + shapely.get_num_interior_rings(polys))
    )


def _check(inp: list[shapely.Polygon], out: list[shapely.Polygon], tol: float) -> None:
    """Every property simplify_polygons promises, for each polygon."""
    assert len(out) == len(inp)
    a, b = np.asarray(inp, dtype=object), np.asarray(out, dtype=object)
    assert np.all(shapely.is_valid(b))
    assert np.all(shapely.covers(a, b))
    assert np.all(shapely.get_num_interior_rings(a) == shapely.get_num_interior_rings(b))
    assert np.all(shapely.get_num_coordinates(b) <= shapely.get_num_coordinates(a))
    simple_in = shapely.is_simple(shapely.boundary(a))
    assert np.all(shapely.is_simple(shapely.boundary(b))[simple_in])  # no new ring contacts
    for p, q in zip(inp, out, strict=True):
        for r_in, r_out in zip(shapely.get_rings(p), shapely.get_rings(q), strict=True):
            c_out = np.asarray(r_out.coords)
            assert len(c_out) >= 4  # at least 3 distinct vertices
            known = {tuple(v) for v in np.asarray(r_in.coords)}
            assert all(tuple(v) in known for v in c_out)
        d = shapely.hausdorff_distance(p.boundary, q.boundary, densify=0.05)
        assert d <= tol + 1e-9


def _halfplane(size: int, theta: float) -> np.ndarray:
    """A square mask blocked below a line at angle ``theta`` through its centre."""
    rr, cc = np.mgrid[0:size, 0:size] + 0.5
    return (rr - size / 2) * math.cos(theta) - (cc - size / 2) * math.sin(theta) > 0


@settings(max_examples=400, deadline=None)
@given(occupancy_grids(), st.sampled_from([0.0, 0.5, 1.0, 1.5, 3.0]))
def test_random_masks_keep_every_promise(mask, tol):
    if mask.all():
        return
    inp = free_space_from_mask(mask, simplify=0)
    _check(inp, simplify_polygons(inp, tol), tol)


@settings(max_examples=40, deadline=None)
@given(st.integers(20, 300), st.floats(0.0, math.pi / 2), st.sampled_from([1.5, 2.0]))
def test_straight_staircase_collapses(size, theta, tol):
    """A digital straight edge is thinner than sqrt(2), so at tol >= sqrt(2) its staircase
    collapses to the few vertices of its obstacle-side hull (O(log size) of them)."""
    inp = free_space_from_mask(_halfplane(size, theta), simplify=0)
    out = simplify_polygons(inp, tol)
    _check(inp, out, tol)
    assert _n_vertices(out) <= 6 + 2 * math.log2(size)


@pytest.mark.parametrize("q", [1, 2, 3, 7])
def test_thin_staircase_collapses_at_tol_one(q):
    """Slopes 1/q have thickness q / sqrt(1 + q^2) < 1, so tol = 1 suffices for them."""
    mask = np.zeros((200, 200), dtype=bool)
    rr, cc = np.mgrid[0:200, 0:200]
    mask[rr * q < cc] = True
    inp = free_space_from_mask(mask, simplify=0)
    out = simplify_polygons(inp, 1.0)
    _check(inp, out, 1.0)
    assert _n_vertices(inp) > 50
    assert _n_vertices(out) <= 8


def _maze(cells: int, seed: int) -> np.ndarray:
    """A perfect maze: 1-pixel corridors on odd coordinates, 1-pixel walls."""
    rng = np.random.default_rng(seed)
    n = 2 * cells + 1
    blocked = np.ones((n, n), dtype=bool)
    seen = np.zeros((cells, cells), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    blocked[1, 1] = False
    while stack:
        r, c = stack[-1]
        nbrs = [
            (r + dr, c + dc)
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0))
            if 0 <= r + dr < cells and 0 <= c + dc < cells and not seen[r + dr, c + dc]
        ]
        if not nbrs:
            stack.pop()
            continue
        nr, nc = nbrs[rng.integers(len(nbrs))]
        seen[nr, nc] = True
        blocked[2 * nr + 1, 2 * nc + 1] = False
        blocked[r + nr + 1, c + nc + 1] = False
        stack.append((nr, nc))
    return blocked


@pytest.mark.parametrize("tol", [1.0, 1.5])
def test_one_pixel_corridors_stay_open(tol):
    """Every free pixel of a 1-pixel maze keeps free area, in one connected polygon."""
    mask = _maze(20, seed=3)
    inp = free_space_from_mask(mask, simplify=0)
    out = simplify_polygons(inp, tol)
    _check(inp, out, tol)
    assert len(out) == 1
    rows, cols = np.nonzero(~mask)
    pixels = shapely.box(cols, rows, cols + 1, rows + 1)
    assert np.all(shapely.area(shapely.intersection(out[0], pixels)) > 0)


def test_ring_drops_collinear_and_keeps_pinch():
    square = np.array([[0, 0], [1, 0], [2, 0], [2, 1], [2, 2], [1, 2], [0, 2], [0, 1]], float)
    assert len(simplify_ring(square, 0.0)) == 4
    # a ring visiting (2, 2) twice (two squares touching at a corner): both visits stay
    bow = np.array([[0, 0], [2, 0], [2, 2], [4, 2], [4, 4], [2, 4], [2, 2], [0, 2]], float)
    out = simplify_ring(bow, 5.0)
    assert sum(1 for v in out if tuple(v) == (2.0, 2.0)) == 2


def test_ring_cuts_only_on_the_obstacle_side():
    """A bump of free space into the obstacle is cut off; read the other way (free on the
    right) it is obstacle sticking into free space, so its apex stays and only the free
    notches beside it are filled."""
    ring = np.array([[0, 0], [4, 0], [4, 4], [2.5, 4], [2, 4.5], [1.5, 4], [0, 4]], float)
    assert len(simplify_ring(ring, 1.0, free_left=True)) == 4
    out = simplify_ring(ring, 1.0, free_left=False)
    assert len(out) == 5
    assert any(tuple(v) == (2.0, 4.5) for v in out)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), "x"])
def test_bad_tolerance(bad):
    with pytest.raises(CdtError):
        simplify_ring(np.zeros((3, 2)), bad)
    with pytest.raises(CdtError):
        simplify_polygons([shapely.box(0, 0, 1, 1)], bad)


def test_bad_ring_shape():
    with pytest.raises(CdtError):
        simplify_ring(np.zeros((4, 3)), 1.0)


def _real_maps() -> list[Path]:
    paths = sorted(MAPS.glob("*.png"))
    paths += [MAPS / "real/authors_thpp/MESS.png", data_file("ros/willow_garage/willow-full.pgm")]
    return paths


@pytest.mark.parametrize("path", _real_maps(), ids=lambda p: p.name)
def test_real_maps(path):
    mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE) < 128
    inp = free_space_from_mask(mask, simplify=0)
    out = simplify_polygons(inp, 1.5)
    a, b = np.asarray(inp, dtype=object), np.asarray(out, dtype=object)
    assert np.all(shapely.is_valid(b))
    assert np.all(shapely.covers(a, b))
    assert np.all(shapely.get_num_interior_rings(a) == shapely.get_num_interior_rings(b))
    assert _n_vertices(out) <= _n_vertices(inp)
