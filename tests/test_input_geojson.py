"""GeoJSON maps: boundary minus obstacles, union of free cells, pinch points, bad documents."""

from __future__ import annotations

import hashlib
import json

import pytest
import shapely
from shapely.geometry import Point, Polygon, box

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.io.readers import read_source


def square(x0, y0, x1, y1):
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def feature(role, coords, kind="Polygon"):
    return {
        "type": "Feature",
        "properties": {"role": role},
        "geometry": {"type": kind, "coordinates": coords},
    }


def write(tmp_path, *features, name="m.geojson", **extra):
    path = tmp_path / name
    path.write_text(json.dumps({"type": "FeatureCollection", "features": list(features), **extra}))
    return path


def free(tmp_path, *features):
    src = read_source(write(tmp_path, *features))
    fs = src.free_space
    assert src.kind == "geojson" and src.occupied is None and src.frame.name == "geojson"
    assert isinstance(fs, shapely.MultiPolygon) and fs.is_valid and not fs.is_empty
    for p in fs.geoms:  # shells counter-clockwise, holes clockwise
        assert p.exterior.is_ccw and not any(r.is_ccw for r in p.interiors)
    return fs


def test_boundary_minus_obstacles(tmp_path):
    fs = free(
        tmp_path,
        feature("boundary", square(0, 0, 10, 10)),
        feature("obstacle", square(2, 2, 4, 4)),
        feature("obstacle", [square(6, 6, 7, 7), square(6, 1, 8, 2)], "MultiPolygon"),
    )
    want = box(0, 0, 10, 10).difference(box(2, 2, 4, 4)).difference(box(6, 6, 7, 7))
    want = want.difference(box(6, 1, 8, 2))
    assert fs.symmetric_difference(want).area < 1e-12
    assert sum(len(p.interiors) for p in fs.geoms) == 3


def test_boundary_holes_are_obstacles(tmp_path):
    fs = free(tmp_path, feature("boundary", square(0, 0, 10, 10) + square(3, 3, 5, 5)))
    assert fs.area == pytest.approx(96.0)
    assert not fs.contains(Point(4, 4))


def test_overlapping_obstacles_merge(tmp_path):
    fs = free(
        tmp_path,
        feature("boundary", square(0, 0, 10, 10)),
        feature("obstacle", square(2, 2, 6, 6)),
        feature("obstacle", square(4, 4, 8, 8)),
        feature("obstacle", square(8, 4, 9, 6)),  # shares an edge with the previous one
    )
    assert len(fs.geoms) == 1 and len(fs.geoms[0].interiors) == 1
    assert fs.area == pytest.approx(100 - 28 - 2)


def blocked_near(fs, x, y, r=1e-6):
    """Every small disc around (x, y) loses area to obstacles (the point is not widened)."""
    disc = Point(x, y).buffer(r)
    return fs.intersection(disc).area < disc.area * (1 - 1e-3)


def test_obstacles_touching_at_a_corner_keep_the_pinch(tmp_path):
    fs = free(
        tmp_path,
        feature("boundary", square(0, 0, 10, 10)),
        feature("obstacle", square(2, 2, 5, 5)),
        feature("obstacle", square(5, 5, 8, 8)),
    )
    assert fs.area == pytest.approx(100 - 18)
    # The corner is on the free-space boundary, not inside it: no passage through it.
    assert fs.boundary.distance(Point(5, 5)) == 0 and not fs.contains(Point(5, 5))
    assert blocked_near(fs, 5, 5)
    # The free space on both sides of the pinch is still connected around the obstacles.
    assert len(fs.geoms) == 1


def test_pinch_against_the_boundary_splits_components(tmp_path):
    fs = free(
        tmp_path,
        feature("boundary", square(0, 0, 10, 10)),
        feature("obstacle", square(5, 0, 10, 5)),
        feature("obstacle", square(0, 5, 5, 10)),
    )
    assert len(fs.geoms) == 2 and fs.area == pytest.approx(50)
    assert blocked_near(fs, 5, 5)


def test_self_intersecting_input_is_made_valid(tmp_path):
    bowtie = [[[2, 2], [6, 6], [6, 2], [2, 6], [2, 2]]]
    fs = free(tmp_path, feature("boundary", square(0, 0, 10, 10)), feature("obstacle", bowtie))
    assert fs.area == pytest.approx(100 - 8)
    assert not fs.contains(Point(3, 4)) and fs.contains(Point(4, 3))


def test_obstacle_outside_or_crossing_the_boundary(tmp_path):
    fs = free(
        tmp_path,
        feature("boundary", square(0, 0, 10, 10)),
        feature("obstacle", square(20, 20, 30, 30)),
        feature("obstacle", square(8, 8, 12, 12)),
    )
    assert fs.area == pytest.approx(96)


def test_free_features_union_and_export_extras_ignored(tmp_path):
    cells = [square(0, 0, 5, 5), square(5, 0, 10, 5), square(5, 5, 10, 10)]
    path = write(
        tmp_path,
        *[feature("free", c) for c in cells],
        feature("cell", square(0, 0, 1, 1)),
        {
            "type": "Feature",
            "properties": {"role": "cutline"},
            "geometry": {"type": "LineString", "coordinates": [[5, 0], [5, 5]]},
        },
        {"type": "Feature", "properties": None, "geometry": None},
    )
    fs = read_source(path).free_space
    assert fs.is_valid and len(fs.geoms) == 1 and fs.area == pytest.approx(75)
    assert len(fs.geoms[0].interiors) == 0


def test_free_cells_touching_at_a_point_stay_pinched(tmp_path):
    fs = free(tmp_path, feature("free", square(0, 0, 5, 5)), feature("free", square(5, 5, 9, 9)))
    assert len(fs.geoms) == 2 and blocked_near(fs, 5, 5)


def test_coordinates_kept_and_hashed(tmp_path):
    path = write(
        tmp_path, feature("boundary", [[[1e4, -3.5, 7.0], [1e4 + 20, -3.5], [1e4 + 20, 16.5]]])
    )
    src = read_source(path)
    assert src.free_space.bounds == (1e4, -3.5, 1e4 + 20, 16.5)
    assert src.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert src.params == {"frame": "geojson"}
    assert src.frame.to_dict() == {"name": "geojson", "origin": [0.0, 0.0], "scale": [1.0, 1.0]}
    assert Polygon(src.free_space.geoms[0].exterior).area == pytest.approx(200)


def test_json_extension_and_content_detection(tmp_path):
    doc = {"type": "FeatureCollection", "features": [feature("boundary", square(0, 0, 1, 1))]}
    for name in ("m.json", "m.data"):
        (tmp_path / name).write_text(json.dumps(doc))
        assert read_source(tmp_path / name).free_space.area == pytest.approx(1)


def expect_error(path, *words):
    with pytest.raises(CdtError) as e:
        read_source(path)
    msg = str(e.value)
    assert "\n" not in msg and path.name in msg
    for w in words:
        assert w in msg
    return msg


@pytest.mark.parametrize(
    "raw",
    [
        "{not json",
        "",
        '{"type": "FeatureCollection", "features": [{"properties": {"role": "boundary"}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[0, 0], [NaN, 0], [1, 1]]]}}]}',
        '{"type": "FeatureCollection", "features": [{"properties": {"role": "boundary"}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[0, 0], [Infinity, 0], [1, 1]]]}}]}',
        '{"type": "FeatureCollection", "features": [{"properties": {"role": "boundary"}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1e999, 0], [1, 1]]]}}]}',
        '{"type": "FeatureCollection", "features": [{"properties": {"role": "boundary"}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1'
        + "0" * 400
        + ", 0], [1, 1]]]}}]}",
    ],
)
def test_unparseable_or_non_finite(tmp_path, raw):
    path = tmp_path / "bad.geojson"
    path.write_text(raw)
    expect_error(path)


@pytest.mark.parametrize(
    "coords",
    [
        [[[0, 0], ["1", 0], [1, 1]]],
        [[[0, 0], [True, 0], [1, 1]]],
        [[[0, 0], [1, 0]]],
        [[[0, 0], [1, 0], [0, 0], [1, 0]]],
        [[[0, 0], [1], [1, 1]]],
        [],
        "square",
    ],
)
def test_bad_coordinates(tmp_path, coords):
    expect_error(write(tmp_path, feature("boundary", coords)), "boundary")


def test_degenerate_boundary(tmp_path):
    path = write(tmp_path, feature("boundary", [[[0, 0], [1, 0], [0, 0], [1, 0], [0, 0]]]))
    expect_error(path, "boundary", "no area")


def test_missing_boundary(tmp_path):
    path = write(tmp_path, feature("obstacle", square(0, 0, 1, 1)))
    expect_error(path, "boundary")


@pytest.mark.parametrize(
    "features",
    [
        [feature("boundary", square(0, 0, 1, 1)), feature("boundary", square(2, 2, 3, 3))],
        [feature("boundary", square(0, 0, 1, 1)), feature("free", square(0, 0, 1, 1))],
        [feature("boundary", [[0, 0], [1, 1]], "LineString")],
        [feature("boundary", square(0, 0, 4, 4)), feature("obstacle", [0, 0], "Point")],
    ],
)
def test_inconsistent_roles(tmp_path, features):
    expect_error(write(tmp_path, *features))


def test_obstacles_cover_everything(tmp_path):
    path = write(
        tmp_path,
        feature("boundary", square(0, 0, 4, 4)),
        feature("obstacle", square(-1, -1, 2, 5)),
        feature("obstacle", square(2, -1, 5, 5)),
    )
    expect_error(path, "no free space")


@pytest.mark.parametrize(
    "doc",
    [
        [1, 2],
        {"type": "Feature"},
        {"type": "FeatureCollection", "features": {}},
        {"type": "FeatureCollection", "features": ["boundary"]},
    ],
)
def test_not_a_feature_collection(tmp_path, doc):
    path = tmp_path / "x.geojson"
    path.write_text(json.dumps(doc))
    expect_error(path)


@pytest.mark.parametrize("kwargs", [dict(frame="pixel"), dict(negate=True), dict(free_thresh=0.1)])
def test_options_that_do_not_apply(tmp_path, kwargs):
    path = write(tmp_path, feature("boundary", square(0, 0, 1, 1)))
    with pytest.raises(CdtError):
        read_source(path, **kwargs)


def test_reads_back_what_export_writes(tmp_path):
    """`cdt export` output (free, cell and cutline features) reads back as the same free space."""
    import numpy as np

    from cdt_cli.build import build_topology
    from cdt_cli.io.geojson_export import topology_to_geojson
    from cdt_cli.io.readers import Source

    occupied = np.zeros((12, 12), bool)
    occupied[3:6, 3:6] = occupied[6:9, 6:9] = True  # two obstacles meeting at corner (6, 6)
    occupied[0, :] = True
    raster = Source(occupied, None, Frame.identity(), "0" * 64, {}, "mem", "image")
    topo, frame, _ = build_topology(raster, simplify=0.0)
    path = tmp_path / "export.geojson"
    path.write_text(json.dumps(topology_to_geojson(topo, frame)))
    fs = read_source(path).free_space
    assert fs.is_valid and fs.area == pytest.approx((~occupied).sum())
    assert blocked_near(fs, 6, 6)
    pixels = shapely.union_all(
        [box(c, r, c + 1, r + 1) for r, c in zip(*np.nonzero(~occupied), strict=True)]
    )
    assert fs.symmetric_difference(pixels).area < 1e-9
