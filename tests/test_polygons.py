"""Free-space polygons: exact at simplify 0, conservative always, valid and oriented."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely
from data_paths import MAPS, data_file, pooled
from hypothesis import given, settings
from hypothesis import strategies as st

from cdt_cli.errors import CdtError
from cdt_cli.geometry.polygons import (
    INFLATE_FACTOR,
    NoRoomError,
    free_space_from_geometry,
    free_space_from_mask,
)

# --- checks -----------------------------------------------------------------------------------


def blocked_frontier(mask: np.ndarray) -> np.ndarray:
    """Boxes of blocked pixels (image outside included) that touch a free pixel, even diagonally."""
    pad = np.pad(mask, 1, constant_values=True)
    near_free = cv2.dilate((~pad).astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    rows, cols = np.nonzero(pad & near_free)
    return shapely.box(cols - 1, rows - 1, cols, rows)


def assert_valid_oriented(polys: list[shapely.Polygon]) -> None:
    arr = np.array(polys, dtype=object)
    assert all(isinstance(p, shapely.Polygon) for p in polys)
    assert np.all(shapely.is_valid(arr)), shapely.is_valid_reason(arr)
    assert np.all(shapely.is_ccw(shapely.get_exterior_ring(arr)))
    interiors = np.array([r for p in polys for r in p.interiors], dtype=object)
    assert not np.any(shapely.is_ccw(interiors))
    union = shapely.union_all(arr)
    assert union.area == pytest.approx(float(shapely.area(arr).sum()), rel=1e-12, abs=1e-9)


def assert_conservative(mask: np.ndarray, polys: list[shapely.Polygon]) -> None:
    """No blocked pixel's open interior meets a polygon's interior (exact GEOS predicates)."""
    if not polys:
        return
    arr = np.array(polys, dtype=object)
    boxes = blocked_frontier(mask)
    poly_i, box_i = shapely.STRtree(boxes).query(arr, predicate="intersects")
    overlap = shapely.relate_pattern(boxes[box_i], arr[poly_i], "T********")
    assert not overlap.any(), f"{overlap.sum()} blocked pixels overlap the free space"
    # A polygon deep inside an obstacle would meet no frontier pixel: it must sit on free pixels.
    pts = shapely.get_coordinates(shapely.point_on_surface(arr))
    cols, rows = np.floor(pts[:, 0]).astype(int), np.floor(pts[:, 1]).astype(int)
    assert not mask[rows, cols].any()


def assert_keeps_far_pixels(mask: np.ndarray, polys: list[shapely.Polygon], margin: float) -> None:
    """Every free pixel centre farther than ``margin`` from all blocked pixels is covered."""
    pad = np.pad((~mask).astype(np.uint8), 1)
    centre_to_centre = cv2.distanceTransform(pad, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)[1:-1, 1:-1]
    far = centre_to_centre - np.sqrt(0.5) > margin + 1e-6
    rows, cols = np.nonzero(far)
    covered = shapely.intersects_xy(shapely.MultiPolygon(polys), cols + 0.5, rows + 0.5)
    assert covered.all(), f"{(~covered).sum()} far free pixels lost"


def assert_exact(mask: np.ndarray, polys: list[shapely.Polygon]) -> None:
    """Simplify 0: the free pixel squares exactly, one polygon per 4-connected component."""
    n, labels = cv2.connectedComponents((~mask).astype(np.uint8), connectivity=4)
    assert len(polys) == n - 1
    if not polys:
        return
    arr = np.array(polys, dtype=object)
    assert float(shapely.area(arr).sum()) == np.count_nonzero(~mask)
    pts = shapely.get_coordinates(shapely.point_on_surface(arr))
    lab = labels[np.floor(pts[:, 1]).astype(int), np.floor(pts[:, 0]).astype(int)]
    assert len(set(lab.tolist())) == len(polys)
    np.testing.assert_array_equal(shapely.area(arr), np.bincount(labels.ravel())[lab])
    coords = shapely.get_coordinates(arr)
    assert np.array_equal(coords, np.round(coords))


def assert_inflated(mask: np.ndarray, polys: list[shapely.Polygon], radius: float) -> None:
    """The output keeps the full disc of ``radius`` away from every blocked pixel."""
    if polys and radius > 0:
        near = shapely.STRtree(blocked_frontier(mask)).query(
            np.array(polys, dtype=object), predicate="dwithin", distance=radius * (1 - 1e-12)
        )
        assert near.shape[1] == 0, f"{near.shape[1]} blocked pixels closer than {radius}"


def raster_inflation_loss(radius: float) -> float:
    """How far from the obstacles free space may be lost to raster inflation: a point is kept
    when its pixel square (sqrt(2) across) keeps the radius."""
    return radius + math.sqrt(2) if radius else 0.0


def inflated(mask: np.ndarray, eps: float, radius: float) -> list[shapely.Polygon]:
    """The polygons of ``mask`` simplified and inflated; none when the radius leaves no room."""
    try:
        return free_space_from_mask(mask, simplify=eps, inflate=radius)
    except NoRoomError:
        return []


# --- masks --------------------------------------------------------------------------------------


@st.composite
def masks(draw) -> np.ndarray:
    """Random masks with speckle, diagonal touches (checkerboards) and one-pixel corridors."""
    h, w = draw(st.integers(1, 24)), draw(st.integers(1, 24))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    mask = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.05, 0.3, 0.5]))
    for _ in range(draw(st.integers(0, 3))):
        r, c = rng.integers(0, h), rng.integers(0, w)
        kind = draw(st.sampled_from(["checker", "corridor", "block", "diagonal"]))
        if kind == "checker":
            rr, cc = np.indices((h - r, w - c))[:, :6, :6]
            mask[r : r + 6, c : c + 6] = (rr + cc) % 2 == 0
        elif kind == "corridor":
            mask[r : r + 3, :] = True
            mask[min(r + 1, h - 1), :] = False
        elif kind == "block":
            mask[r : r + 5, c : c + 5] = True
        else:
            k = np.arange(min(h - r, w - c))
            mask[r + k, c + k] = True
    return mask


@settings(max_examples=150, deadline=None)
@given(masks())
def test_exact_polygons_are_the_free_pixels(mask):
    polys = free_space_from_mask(mask, simplify=0)
    assert_valid_oriented(polys)
    assert_exact(mask, polys)
    assert_conservative(mask, polys)


@settings(max_examples=100, deadline=None)
@given(masks(), st.sampled_from([0.5, 1.0, 2.5]), st.sampled_from([0.0, 0.7, 2.0]))
def test_simplified_and_inflated_polygons_are_conservative(mask, eps, radius):
    polys = inflated(mask, eps, radius)
    assert_valid_oriented(polys)
    assert_conservative(mask, polys)
    assert_inflated(mask, polys, radius)
    assert_keeps_far_pixels(mask, polys, eps + 1 + raster_inflation_loss(radius))


@settings(max_examples=40, deadline=None)
@given(masks(), st.sampled_from([0.5, 3.0]))
def test_inflation_without_simplification(mask, radius):
    polys = inflated(mask, 0, radius)
    assert_valid_oriented(polys)
    assert_inflated(mask, polys, radius)
    assert_keeps_far_pixels(mask, polys, radius + math.sqrt(0.5) if radius else 0.0)


def test_diagonal_touch_never_connects():
    mask = np.array([[0, 1], [1, 0]], dtype=bool)
    assert len(free_space_from_mask(mask, simplify=0)) == 2
    checker = (np.indices((7, 9)).sum(axis=0) % 2).astype(bool)
    polys = free_space_from_mask(checker, simplify=0)
    assert len(polys) == np.count_nonzero(~checker)
    # A blocked pixel inside a room touching the wall at one corner: a hole pinched to the shell.
    room = np.zeros((5, 5), dtype=bool)
    room[0, 0] = room[1, 1] = True
    (poly,) = free_space_from_mask(room, simplify=0)
    assert len(poly.interiors) == 1 and poly.is_valid
    assert poly.exterior.intersection(poly.interiors[0]).geom_type == "Point"


def test_simplify_reduces_vertices_on_staircases():
    yy, xx = np.mgrid[:200, :200]
    mask = (xx - 100) ** 2 + (yy - 100) ** 2 < 60**2
    exact = free_space_from_mask(mask, simplify=0)
    simple = free_space_from_mask(mask, simplify=2.0)
    count = shapely.get_num_coordinates
    assert count(simple[0]) < count(exact[0]) / 2
    assert_conservative(mask, simple)


def test_progress_is_reported_for_large_masks():
    mask = np.zeros((2100, 2100), dtype=bool)
    mask[500:600, 500:1500] = True
    messages: list[str] = []
    polys = free_space_from_mask(mask, simplify=1.0, inflate=1.0, progress=messages.append)
    assert messages and all(isinstance(m, str) and m for m in messages)
    assert len(polys) == 1


def test_fully_blocked_and_fully_free():
    assert free_space_from_mask(np.ones((4, 6), dtype=bool)) == []
    (poly,) = free_space_from_mask(np.zeros((4, 6), dtype=bool), simplify=0)
    assert poly.equals(shapely.box(0, 0, 6, 4))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"occupied": np.zeros((2, 2, 2), bool)},
        {"occupied": np.zeros((0, 3), bool)},
        {"occupied": np.zeros((3, 3), float)},
        {"occupied": np.zeros((3, 3), bool), "simplify": -1},
        {"occupied": np.zeros((3, 3), bool), "inflate": float("nan")},
        {"occupied": np.zeros((3, 3), bool), "simplify": "x"},
    ],
)
def test_bad_mask_input_is_a_user_error(kwargs):
    with pytest.raises(CdtError):
        free_space_from_mask(**kwargs)


# --- geometry input -----------------------------------------------------------------------------


def test_geometry_exact_when_not_simplified():
    world = shapely.box(0, 0, 10, 10)
    obstacles = shapely.union_all([shapely.box(2, 2, 4, 4), shapely.box(4, 4, 6, 6)])
    free = world.difference(obstacles)
    polys = free_space_from_geometry(free)
    assert_valid_oriented(polys)
    assert shapely.union_all(polys).equals(free)
    assert sum(len(p.interiors) for p in polys) >= 1  # the corner touch stays closed


@pytest.mark.parametrize(("eps", "radius"), [(0.0, 0.5), (0.3, 0.0), (0.3, 1.2)])
def test_geometry_inflated_and_simplified_is_conservative(eps, radius):
    world = shapely.Point(0, 0).buffer(20, quad_segs=32)
    rng = np.random.default_rng(3)
    centres = rng.uniform(-15, 15, (12, 2))
    obstacles = shapely.union_all(shapely.buffer(shapely.points(centres), 1.5, quad_segs=16))
    free = world.difference(obstacles)
    polys = free_space_from_geometry(free, simplify=eps, inflate=radius)
    assert_valid_oriented(polys)
    blocked = [obstacles, shapely.Point(0, 0).buffer(40).difference(world)]
    for geom in blocked:
        assert shapely.distance(shapely.MultiPolygon(polys), geom) >= radius - 1e-9
    assert shapely.union_all(polys).difference(free).area < 1e-9
    k = INFLATE_FACTOR
    core = free.buffer(-(eps + radius * k) - 1e-6)
    assert core.difference(shapely.union_all(polys)).area < 1e-9


@pytest.mark.parametrize(
    "geom",
    [
        shapely.Polygon([(0, 0), (2, 2), (2, 0), (0, 2)]),  # bow tie: invalid
        shapely.LineString([(0, 0), (1, 1)]),
        "not a geometry",
    ],
)
def test_bad_geometry_is_a_user_error(geom):
    with pytest.raises(CdtError):
        free_space_from_geometry(geom)


# --- real maps ----------------------------------------------------------------------------------


def read_mask(path: Path) -> np.ndarray:
    """MovingAI .map (., G, S free) or image (grey < 128 or unknown 205 blocked)."""
    if path.suffix == ".map":
        lines = path.read_text().splitlines()
        start = next(i for i, line in enumerate(lines) if line.strip() == "map") + 1
        grid = np.array([list(line) for line in lines[start:] if line])
        return ~np.isin(grid, [".", "G", "S"])
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    return (grey < 128) | (grey == 205)


# SLAM maps, anti-aliased drawings and MovingAI grids; the SLAM maps are the
# bundled ones and permissively licensed copies in tests/data.
REAL_MAPS = [
    MAPS / "real/turtlebot3_world/turtlebot3_world.pgm",
    MAPS / "real/aws_small_house/map.pgm",
    data_file("ros/willow_garage/willow-2010-02-18-0.10.pgm"),
    data_file("ros/aws_robomaker/bookstore/map.pgm"),
    data_file("ros/turtlebot3/pr434_office/map_office_raw.pgm"),
    MAPS / "real/authors_thpp/MESS.png",
    data_file("authors/kSNPP/realMap2_Dil.png"),
    data_file("movingai/dao/den501d.map"),
    data_file("movingai/bgmaps/AR0500SR.map"),
]


@pytest.mark.parametrize("path", REAL_MAPS, ids=lambda p: p.name)
def test_real_maps_exact(path):
    mask = read_mask(path)
    exact = free_space_from_mask(mask, simplify=0)
    assert_valid_oriented(exact)
    assert_exact(mask, exact)
    assert_conservative(mask, exact)


@pytest.mark.parametrize("path", REAL_MAPS, ids=lambda p: p.name)
@pytest.mark.parametrize(("eps", "radius"), [(1.0, 0.0), (1.0, 2.0)])
def test_real_maps_simplified(path, eps, radius):
    mask = read_mask(path)
    polys = inflated(mask, eps, radius)
    assert_valid_oriented(polys)
    assert_conservative(mask, polys)
    assert_inflated(mask, polys, radius)
    assert_keeps_far_pixels(mask, polys, eps + 1 + raster_inflation_loss(radius))


BUNDLED = MAPS
# every bundled map as build-map reads it: the images and ROS YAMLs under maps/
BUNDLED_MAPS = sorted(
    str(p.relative_to(MAPS)) for p in MAPS.rglob("*") if p.suffix in (".png", ".yaml")
)


@functools.cache
def bundled_mask(name: str) -> np.ndarray:
    """A bundled map's blocked pixels in the pixel frame, read once for every (eps, radius)."""
    from cdt_cli.io.readers import read_source

    src = read_source(BUNDLED / name, frame="pixel" if name.endswith(".yaml") else None)
    mask = pooled(src.occupied)
    mask.flags.writeable = False  # shared by the tests: none may change it
    return mask


@pytest.mark.parametrize("name", BUNDLED_MAPS)
@pytest.mark.parametrize(("eps", "radius"), [(0.0, 0.0), (1.0, 0.0), (1.0, 2.0)])
def test_bundled_maps(name, eps, radius):
    """Every bundled map, as build-map reads it (thresholds, unknown as obstacle; museum.png
    pooled to PROPERTY_PIXELS)."""
    mask = bundled_mask(name)
    polys = inflated(mask, eps, radius)
    assert_valid_oriented(polys)
    assert_conservative(mask, polys)
    assert_inflated(mask, polys, radius)
    if eps == 0 and radius == 0:
        assert_exact(mask, polys)
    else:
        assert_keeps_far_pixels(mask, polys, eps + 1 + raster_inflation_loss(radius))
