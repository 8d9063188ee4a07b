"""Robot radius on rasters: conservative (checked exactly), valid, never a failed build on a
valid map; vanishing radii are no inflation, radii with no room are refused quickly."""

from __future__ import annotations

import math
from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely
from cli_run import run_cli
from data_paths import pooled
from hypothesis import given, settings
from hypothesis import strategies as st
from test_dissection import check_topology
from test_polygons import BUNDLED_MAPS, assert_keeps_far_pixels, assert_valid_oriented, masks
from test_simplify import _maze

from cdt_cli.build import build_topology
from cdt_cli.errors import CdtError
from cdt_cli.geometry import polygons
from cdt_cli.geometry.polygons import NoRoomError, free_space_from_geometry, free_space_from_mask
from cdt_cli.io.readers import read_source
from cdt_cli.mesh.dissection import dissect

MAPS = Path(__file__).resolve().parents[1] / "maps"
RADII = [0.5, 1.0, 2.0, 3.0, 5.0]


# --- an exact check, independent of cdt_cli ------------------------------------------------------


def _dyadic_scale(values: np.ndarray) -> int:
    """A power of two that makes every (dyadic) float in ``values`` an integer."""
    return max([1, *(float(v).as_integer_ratio()[1] for v in np.unique(values))])


def _at_least(num: np.ndarray, den: np.ndarray, p: int, q: int) -> np.ndarray:
    """num / den >= p / q, exactly, for arrays of integers (compared as Python ints)."""
    return num.astype(object) * q >= den.astype(object) * p


def assert_clear_of_blocked(mask: np.ndarray, polys: list[shapely.Polygon], radius: float) -> None:
    """Every point of the free space is at least ``radius`` from every blocked pixel square and
    from the image's outside, in exact integer arithmetic (GEOS only preselects pairs)."""
    if not polys:
        return
    h, w = mask.shape
    arr = np.array(polys, dtype=object)
    x0, y0, x1, y1 = shapely.total_bounds(arr)
    r = Fraction(radius)
    assert min(Fraction(x0), Fraction(y0)) >= r and Fraction(w) - Fraction(x1) >= r
    assert Fraction(h) - Fraction(y1) >= r
    # The blocked square nearest to a free point touches a free pixel (the pixel just before
    # it on the shortest segment), and the image's outside is checked above.
    pad = np.pad(mask, 1, constant_values=True)
    near_free = cv2.dilate((~pad).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    rows, cols = np.nonzero(pad[1:-1, 1:-1] & near_free[1:-1, 1:-1])
    boxes = shapely.box(cols, rows, cols + 1, rows + 1)
    coords, ring_of = shapely.get_coordinates(shapely.get_rings(arr), return_index=True)
    same = ring_of[1:] == ring_of[:-1]
    segs = shapely.linestrings(np.stack([coords[:-1][same], coords[1:][same]], axis=1))
    seg_i, box_i = shapely.STRtree(boxes).query(
        segs, predicate="dwithin", distance=radius * (1 + 1e-6) + 1e-9
    )
    # Scale to integers: segment a-b, square [c, c + d] x [r, r + d], radius**2 = p / q.
    d = _dyadic_scale(coords)
    a = (coords[:-1][same][seg_i] * d).astype(np.int64)
    b = (coords[1:][same][seg_i] * d).astype(np.int64)
    lo = np.stack([cols[box_i], rows[box_i]], axis=1).astype(np.int64) * d
    hi = lo + d
    r2 = (r * d) ** 2
    p, q = r2.numerator, r2.denominator
    # Separating axes (x, y, the segment's normal) decide whether the segment meets the
    # closed square (strictly separated on none) or its open interior (weakly on none).
    u = b - a
    corners = [np.stack([cx[:, 0], cy[:, 1]], axis=1) for cx in (lo, hi) for cy in (lo, hi)]
    side = np.stack(
        [np.sign(u[:, 0] * (k[:, 1] - a[:, 1]) - u[:, 1] * (k[:, 0] - a[:, 0])) for k in corners]
    )
    lo_ab, hi_ab = np.minimum(a, b), np.maximum(a, b)
    apart = (
        np.any((hi_ab < lo) | (lo_ab > hi), axis=1)
        | np.all(side > 0, axis=0)
        | np.all(side < 0, axis=0)
    )
    weakly_apart = (
        np.any((hi_ab <= lo) | (lo_ab >= hi), axis=1)
        | np.all(side >= 0, axis=0)
        | np.all(side <= 0, axis=0)
    )
    ok = weakly_apart & (apart | (p == 0))  # at radius 0 free space may touch a blocked pixel
    one = np.ones(len(seg_i), dtype=np.int64)
    for end in (a, b):  # endpoint to square
        gap = np.maximum(np.maximum(lo - end, end - hi), 0)
        ok &= _at_least((gap**2).sum(axis=1), one, p, q)
    len2 = (u**2).sum(axis=1)
    for k in corners:  # square corner to segment
        wv = k - a
        t = (wv * u).sum(axis=1)
        to_a = (wv**2).sum(axis=1)
        to_b = ((k - b) ** 2).sum(axis=1)
        cross = u[:, 0] * wv[:, 1] - u[:, 1] * wv[:, 0]
        inner = (t > 0) & (t < len2)
        num = np.where(t <= 0, to_a, to_b).astype(object)
        num[inner] = cross[inner].astype(object) ** 2
        den = np.where(inner, len2, 1)
        ok &= _at_least(num, den, p, q)
    # A square no edge enters is inside or outside the free space as a whole: its centre says.
    poly_i, box_j = shapely.STRtree(boxes).query(arr, predicate="intersects")
    shapely.prepare(arr)
    centre_in = shapely.contains_xy(arr[poly_i], cols[box_j] + 0.5, rows[box_j] + 0.5)
    assert not centre_in.any(), f"{centre_in.sum()} blocked pixels inside the free space"
    pts = shapely.get_coordinates(shapely.point_on_surface(arr))  # not deep inside an obstacle
    on_blocked = mask[np.floor(pts[:, 1]).astype(int), np.floor(pts[:, 0]).astype(int)]
    assert not on_blocked.any(), f"{on_blocked.sum()} polygons inside blocked pixels"
    bad = np.flatnonzero(~ok)
    assert len(bad) == 0, (
        f"{len(bad)} free-space edges closer than {radius} to a blocked "
        f"pixel, e.g. {a[bad[0]] / d}-{b[bad[0]] / d} and {lo[bad[0]] / d}"
    )


def test_the_exact_check_finds_what_is_too_close():
    mask = np.zeros((8, 8), dtype=bool)
    mask[3, 3] = True
    exact = free_space_from_mask(mask, simplify=0)
    assert_clear_of_blocked(mask, exact, 0.0)
    with pytest.raises(AssertionError):
        assert_clear_of_blocked(mask, exact, 1e-9)
    # A free pixel's square is 1 from the square two columns on; 1 + 2**-40 is too far.
    mask[:] = True
    mask[1:7, 1:7] = False
    mask[3, 3] = True
    ring = shapely.box(5, 5, 6, 6)
    assert_clear_of_blocked(mask, [ring], 1.0)
    with pytest.raises(AssertionError):
        assert_clear_of_blocked(mask, [ring], 1.0 + 2**-40)
    # Overlapping a blocked pixel, or holding one whole, is found at any radius.
    for poly in (shapely.box(2.5, 2.5, 3.5, 3.5), shapely.box(2, 2, 5, 5)):
        with pytest.raises(AssertionError, match="blocked pixels"):
            assert_clear_of_blocked(mask, [poly], 0.0)
    # Only the middle of a diagonal edge comes near the blocked square: 0.25 / sqrt(2).
    tri = shapely.Polygon([(1.25, 1.25), (4.5, 1.25), (1.25, 4.5)])
    assert_clear_of_blocked(mask, [tri], 0.125)
    with pytest.raises(AssertionError, match="free-space edges"):
        assert_clear_of_blocked(mask, [tri], 0.2)


def clear_pixels(mask: np.ndarray, radius: float) -> np.ndarray:
    """Brute force: free pixels whose square keeps ``radius`` from all blocked squares and the
    outside (the squared gap between pixel squares is an integer)."""
    h, w = mask.shape
    rr, cc = np.indices(mask.shape)
    border = np.minimum(np.minimum(rr, cc), np.minimum(h - 1 - rr, w - 1 - cc)) ** 2
    out = np.zeros(mask.shape, dtype=bool)
    br, bc = np.nonzero(mask)
    r2 = Fraction(radius) ** 2
    for r, c in zip(*np.nonzero(~mask), strict=True):
        gx = np.maximum(np.abs(bc - c) - 1, 0)
        gy = np.maximum(np.abs(br - r) - 1, 0)
        best = min([int(border[r, c]), *(gx * gx + gy * gy).tolist()])
        out[r, c] = best >= r2
    return out


def inflated_or_none(mask: np.ndarray, eps: float, radius: float) -> list[shapely.Polygon]:
    try:
        return free_space_from_mask(mask, simplify=eps, inflate=radius)
    except NoRoomError as e:
        assert not clear_pixels(mask, radius).any()
        assert clear_pixels(mask, e.largest).any()
        return []


# --- properties ---------------------------------------------------------------------------------


@settings(max_examples=120, deadline=None)
@given(masks(), st.sampled_from([0.3, 0.5, 1.0, 1.5, 2.0, 2.9, 3.0, 5.0]))
def test_inflated_free_space_is_exactly_the_clear_pixels(mask, radius):
    polys = inflated_or_none(mask, 0.0, radius)
    assert_valid_oriented(polys) if polys else None
    assert_clear_of_blocked(mask, polys, radius)
    clear = clear_pixels(mask, radius)
    assert sum(p.area for p in polys) == np.count_nonzero(clear)
    assert_keeps_far_pixels(mask, polys, radius + math.sqrt(0.5) + 1e-9)


@settings(max_examples=80, deadline=None)
@given(masks(), st.sampled_from([0.0, 1.0, 2.0]), st.sampled_from([0.5, 1.0, 2.0, 3.0, 5.0]))
def test_inflated_maps_dissect_validly(mask, eps, radius):
    polys = inflated_or_none(mask, eps, radius)
    assert_clear_of_blocked(mask, polys, radius)
    if polys:
        h, w = mask.shape
        t = dissect(polys, (0.0, 0.0, float(w), float(h)))
        check_topology(t, polys)  # includes cutlines = cells - components + holes


def test_dilation_and_distance_transform_agree():
    """Small radii dilate, large ones threshold a distance transform: the same pixels."""
    from cdt_cli.geometry import polygons

    rng = np.random.default_rng(7)
    for _ in range(25):
        h, w = rng.integers(5, 40, 2)
        mask = rng.random((h, w)) < rng.choice([0.01, 0.05, 0.2])
        for radius in (0.5, 2.0, 4.5, 7.0, 11.99, 12.0):
            if not clear_pixels(mask, radius).any():
                continue
            dilated = polygons._inflated_pixels(mask, radius)
            old = polygons.DILATE_MAX_SQUARED
            polygons.DILATE_MAX_SQUARED = 0
            try:
                transformed = polygons._inflated_pixels(mask, radius)
            finally:
                polygons.DILATE_MAX_SQUARED = old
            np.testing.assert_array_equal(dilated, transformed)
            np.testing.assert_array_equal(dilated, clear_pixels(mask, radius))


# --- radii at the extremes ------------------------------------------------------------------------


def test_vanishing_radius_is_no_inflation():
    mask = np.zeros((12, 12), dtype=bool)
    mask[4:6, 4:6] = True
    exact = free_space_from_mask(mask, simplify=0)
    for radius in (1e-300, 1e-20, 1e-12):
        polys = free_space_from_mask(mask, simplify=0, inflate=radius)
        assert [p.equals(q) for p, q in zip(polys, exact, strict=True)] == [True]
    world = shapely.box(0, 0, 10, 10)
    free = world.difference(shapely.box(3, 3, 5, 5))
    for radius in (1e-300, 1e-20, 1e-12):
        (poly,) = free_space_from_geometry(free, inflate=radius)
        assert len(poly.interiors) == 1 and poly.covered_by(free)
        assert shapely.box(3, 3, 5, 5).intersection(poly).area == 0


def test_radius_without_room_names_the_largest_that_fits():
    mask = np.zeros((10, 10), dtype=bool)
    mask[3:5, 3:5] = True
    for radius in (2.0001, 3.0, 1e6, 1e308):
        with pytest.raises(NoRoomError, match=r"largest radius that fits: 2 px") as err:
            free_space_from_mask(mask, inflate=radius)
        assert isinstance(err.value, CdtError) and err.value.largest == 2.0
    polys = free_space_from_mask(mask, simplify=0, inflate=2.0)
    assert_clear_of_blocked(mask, polys, 2.0)
    assert sum(p.area for p in polys) == np.count_nonzero(clear_pixels(mask, 2.0)) > 0
    assert free_space_from_geometry(shapely.box(0, 0, 10, 10), inflate=1e308) == []


@pytest.mark.parametrize("radius", ["0.5", "10", "1e308"])
def test_no_room_on_a_512_maze_is_refused_before_tracing(tmp_path, radius, monkeypatch):
    """A radius with no room is refused on the raster, before anything is traced (so in a
    fraction of a second whatever the map: bench_inflate.py measures it)."""
    occ = _maze(256, 1)[:512, :512]  # 1-pixel corridors and walls
    path = tmp_path / "maze.png"
    cv2.imwrite(str(path), np.where(occ, 0, 255).astype(np.uint8))
    src = read_source(path)

    def no_tracing(*_args, **_kwargs):
        raise AssertionError("traced a map that has no room for the radius")

    with monkeypatch.context() as m:
        m.setattr(polygons, "_exact_rings", no_tracing)
        with pytest.raises(NoRoomError):
            build_topology(src, inflate=float(radius))
    code, _, err = run_cli(
        "build-map", str(path), "--inflate", radius, "-o", str(tmp_path / "m.cdtmap")
    )
    assert code == 2 and "largest radius that fits: 0 px" in err and err.count("\n") == 1


# --- every bundled map at every radius ------------------------------------------------------------


@pytest.mark.parametrize("name", BUNDLED_MAPS)
def test_bundled_maps_build_inflated_and_stay_clear(name):
    """As build-map runs it (YAML radii in metres: 1, 2, 4 resolutions), then checked exactly
    in the pixel frame (museum.png pooled to PROPERTY_PIXELS)."""
    path = MAPS / name
    src = read_source(path)
    if name.endswith(".yaml"):
        pixel = read_source(path, frame="pixel").occupied
    else:
        pixel = pooled(src.occupied)
        src = replace(src, occupied=pixel)
    res = src.frame.length_to_pixels(1.0) if name.endswith(".yaml") else 1.0
    radii = [1.0, 2.0, 4.0] if name.endswith(".yaml") else RADII
    for radius in radii:
        topo, _, _ = build_topology(src, inflate=radius / res)
        assert topo.n_cells > 0
        for eps in (0.0, 1.0):
            polys = free_space_from_mask(pixel, simplify=eps, inflate=radius)
            assert_clear_of_blocked(pixel, polys, radius)


@pytest.mark.parametrize(
    "name", ["cluttered.png", "real/nav2_depot/depot.yaml", "real/aws_small_house/map.yaml"]
)
def test_geometry_inflation_dissects_and_stays_clear(name):
    """Free-space geometry (as a GeoJSON map gives it) is offset by GEOS, snap-rounded: it
    must still dissect and keep the radius from every blocked pixel it came from."""
    occ = read_source(MAPS / name, frame="pixel").occupied
    free = shapely.MultiPolygon(free_space_from_mask(occ))
    h, w = occ.shape
    for radius in (0.7, 2.0, 5.0):
        polys = free_space_from_geometry(free, inflate=radius)
        assert_valid_oriented(polys)
        assert_clear_of_blocked(occ, polys, radius)
        check_topology(dissect(polys, (0.0, 0.0, float(w), float(h))), polys)
