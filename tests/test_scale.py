"""Scale: the vertex limit refuses big maps early, and builds grow linearly with the map."""

from __future__ import annotations

import tracemalloc
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest
import shapely
from cli_run import error_line, run_cli
from scale_maps import save_png, speckle, star_geojson, write_json
from shapely.geometry import Polygon, box

import cdt_cli
from cdt_cli import CdtError
from cdt_cli.budget import BYTES_PER_VERTEX, DEFAULT_MAX_VERTICES
from cdt_cli.build import vertex_count
from cdt_cli.io.readers.geojson import free_space_of


@pytest.fixture(scope="module")
def star(tmp_path_factory) -> Path:
    """A 1000-vertex star obstacle in a square (1004 free-space vertices)."""
    return write_json(star_geojson(1000), tmp_path_factory.mktemp("star") / "star.geojson")


@pytest.fixture(scope="module")
def noisy(tmp_path_factory) -> Path:
    """A 60 x 60 speckle scan (30 % blocked)."""
    return save_png(speckle(60), tmp_path_factory.mktemp("speckle") / "speckle.png")


def test_geojson_over_the_vertex_limit_is_refused_in_one_line(star, tmp_path):
    out = tmp_path / "o.cdtmap"
    line = error_line(*run_cli("build-map", star, "--max-vertices", "1000", "-o", out)[::2])
    assert "1,004 vertices" in line and "--max-vertices 1,000" in line, line
    assert "--simplify" in line and "--close" not in line, line  # --close is for rasters
    assert not out.exists()
    code, _, err = run_cli("build-map", star, "--max-vertices", "1004", "-q", "-o", out)
    assert code == 0 and out.exists(), err


def test_raster_over_the_vertex_limit_names_close_and_simplify(noisy, tmp_path):
    out = tmp_path / "o.cdtmap"
    limit = cdt_cli.build_map(noisy).meta["summary"]["vertices"] - 1  # passes the first count
    code, _, err = run_cli("build-map", noisy, "--max-vertices", str(limit), "-o", out)
    line = error_line(code, err)
    assert "after tracing and simplifying" in line and f"--max-vertices {limit:,}" in line, line
    assert "--close" in line and "--simplify" in line, line
    assert not out.exists()
    line = error_line(*run_cli("build-map", noisy, "--max-vertices", "50", "-o", out)[::2])
    assert "counted before tracing" in line and "--close" in line, line


def test_the_limit_counts_the_built_maps_vertices(noisy):
    built = cdt_cli.build_map(noisy).meta["summary"]["vertices"]
    assert cdt_cli.build_map(noisy, max_vertices=built).meta["summary"]["vertices"] == built
    with pytest.raises(CdtError, match=f"{built:,} vertices"):
        cdt_cli.build_map(noisy, max_vertices=built - 1)


def test_api_raises_and_bad_limits_are_usage_errors(star, tmp_path):
    with pytest.raises(CdtError, match="max-vertices"):
        cdt_cli.build_map(star, max_vertices=10)
    for bad in (0, -3, 2.5, True, "many"):
        with pytest.raises(CdtError, match="--max-vertices must be"):
            cdt_cli.build_map(star, max_vertices=bad)
    out = tmp_path / "o.cdtmap"
    for bad in ("0", "-5", "many"):
        code, _, err = run_cli("build-map", star, "--max-vertices", bad, "-o", out)
        error_line(code, err)
        assert not out.exists()
    assert DEFAULT_MAX_VERTICES >= 1_000_000  # the default takes the maps the issue names


def test_plan_takes_the_limit_too(star, tmp_path):
    code, _, err = run_cli(
        "plan", star, "--start", "1", "1", "--goal", "999", "999", "--max-vertices", "99",
        "--cache-dir", tmp_path, "-q",
    )  # fmt: skip
    assert "--max-vertices 99" in error_line(code, err)


def _star_build(vertices: int, folder: Path) -> tuple[int, int, int]:
    """(vertices, .cdtmap bytes, traced peak bytes of build_map + save) of a star obstacle.

    Notches at radius 380 keep GEOS's validity checks of the input fast (deep thin spikes make
    them quadratic); the dissection is the same fan of thin cells from the square's corners."""
    src = write_json(star_geojson(vertices, r_in=380.0), folder / f"star{vertices}.geojson")
    out = folder / f"star{vertices}.cdtmap"
    tracemalloc.start()
    try:
        m = cdt_cli.build_map(src)
        m.save(out)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return m.meta["summary"]["vertices"], out.stat().st_size, peak


def test_map_size_and_build_memory_are_linear_in_vertices(tmp_path):
    cdt_cli.build_map(write_json(star_geojson(200), tmp_path / "warm.geojson"))  # load kernels
    runs = [_star_build(n, tmp_path) for n in (10_000, 20_000, 40_000)]
    for (v0, size0, peak0), (v1, size1, peak1) in pairwise(runs):
        assert v1 > 1.9 * v0
        assert size1 / size0 <= 2.5, (v0, size0, v1, size1)
        assert peak1 / peak0 <= 2.5, (v0, peak0, v1, peak1)
    v, size, peak = runs[-1]
    assert size <= 200 * v and peak <= BYTES_PER_VERTEX * v, (v, size, peak)


@pytest.mark.parametrize("seed", range(4))
def test_the_count_before_tracing_never_exceeds_the_traced_one(seed):
    """raster_vertex_floor is a lower bound (so refusing on it is never wrong): speckle of
    density 0.1-0.4, and its Euler number matches the components labelled one by one."""
    from scipy import ndimage

    from cdt_cli.build import raster_vertex_floor
    from cdt_cli.geometry.polygons import free_space_from_mask

    rng = np.random.default_rng(seed)
    for _ in range(3):
        h, w = (int(v) for v in rng.integers(20, 120, 2))
        blocked = rng.random((h, w)) < rng.uniform(0.1, 0.4)
        framed = np.pad(blocked, 1, constant_values=True)
        obstacles = ndimage.label(framed, structure=np.ones((3, 3)))[1]
        free = ndimage.label(~framed)[1]
        floor = raster_vertex_floor(blocked)
        assert floor == 3 * max(obstacles - free + 1, 0)
        for eps in (0.0, 1.0, 3.0):
            assert floor <= vertex_count(free_space_from_mask(blocked, simplify=eps))


@pytest.mark.parametrize("seed", range(3))
def test_the_shape_bound_holds_every_count_before_tracing(seed):
    """vertex_floor_bound (which lets rasters that cannot reach the budget skip the count) is
    at least the count: isolated blocked pixels on every other row and column, the most
    obstacle components a raster can hold, and random speckle."""
    from cdt_cli.build import raster_vertex_floor, vertex_floor_bound

    rng = np.random.default_rng(seed)
    for _ in range(4):
        h, w = (int(v) for v in rng.integers(1, 60, 2))
        dots = np.zeros((h, w), dtype=bool)
        dots[rng.integers(0, 2) :: 2, rng.integers(0, 2) :: 2] = True
        for blocked in (dots, rng.random((h, w)) < rng.uniform(0.1, 0.6)):
            floor = raster_vertex_floor(blocked)
            for limit in (0, floor - 1, 10**9):  # the run count and the shape bound
                assert floor <= vertex_floor_bound(blocked, limit)
    corners = np.zeros((9, 11), dtype=bool)
    corners[::2, ::2] = True  # one obstacle component per 2 x 2 block, the most there can be
    assert raster_vertex_floor(corners) <= vertex_floor_bound(corners, 0)


def test_a_speckled_raster_is_refused_before_tracing(noisy, monkeypatch):
    import cdt_cli.build

    def not_traced(*args, **kwargs):
        raise AssertionError("traced a map the count before tracing refuses")

    monkeypatch.setattr(cdt_cli.build, "free_space_from_mask", not_traced)
    with pytest.raises(CdtError, match=r"vertices or more \(counted before tracing\)"):
        cdt_cli.build_map(noisy, max_vertices=100)


def _boundary_and(*obstacles) -> dict:
    """A GeoJSON map: the 10 x 10 square minus the given shapely polygons."""

    def feature(role: str, poly) -> dict:
        rings = [[list(p) for p in r.coords] for r in (poly.exterior, *poly.interiors)]
        return {
            "type": "Feature",
            "properties": {"role": role},
            "geometry": {"type": "Polygon", "coordinates": rings},
        }

    features = [feature("boundary", box(0, 0, 10, 10))]
    features += [feature("obstacle", o) for o in obstacles]
    return {"type": "FeatureCollection", "features": features}


@pytest.mark.parametrize(
    "obstacles",
    [
        (box(1, 1, 2, 2), box(3, 3, 4, 4)),  # strictly inside, apart: become holes directly
        (box(1, 1, 3, 3), box(2, 2, 4, 4)),  # overlapping: merged first
        (box(1, 1, 2, 2), box(2, 2, 3, 3)),  # touching at a corner: a closed pinch
        (box(0, 0, 2, 2), box(5, 5, 6, 6)),  # touching the boundary: the overlay
        (Polygon(box(1, 1, 9, 9).exterior, [box(2, 2, 8, 8).exterior.coords]),),  # with a hole
    ],
)
def test_obstacles_as_holes_give_the_overlays_free_space(obstacles):
    got = free_space_of(_boundary_and(*obstacles))
    want = box(0, 0, 10, 10).difference(shapely.union_all(obstacles))
    assert got.is_valid and got.symmetric_difference(want).area == 0
    assert len(got.geoms) == len(shapely.get_parts(want))
