"""GeoJSON export and rendering of a topology."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from data_paths import MAPS, data_file
from hypothesis import given, settings
from hypothesis import strategies as st
from test_formats import fan, square_with_hole, topology_from_cells, two_triangles

from cdt_cli.geometry.frame import Frame
from cdt_cli.io.geojson_export import topology_to_geojson
from cdt_cli.io.render import (
    CELL_PALETTE,
    FREE,
    OBSTACLE,
    MapCanvas,
    add_legend,
    cell_colours,
    render_topology,
    write_png,
)

SAMPLES = {
    "two-triangles": two_triangles,
    "square-with-hole": square_with_hole,
    "fan": lambda: fan(12),
}


def shoelace(ring: list[list[float]]) -> float:
    xy = np.asarray(ring, np.float64)
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x[:-1], y[1:]) - np.dot(y[:-1], x[1:]))


# A world-like frame: y up, 0.5 units per pixel, origin at the image's bottom-left.
FLIP = Frame("world", (-3.0, 3.0), (0.5, -0.5))


# ---------------------------------------------------------------- GeoJSON


@pytest.mark.parametrize("make", SAMPLES.values(), ids=SAMPLES.keys())
def test_geojson_structure(make) -> None:
    t = make()
    gj = json.loads(json.dumps(topology_to_geojson(t)))  # plain json all the way down
    assert gj["type"] == "FeatureCollection"
    by_role: dict[str, list[dict]] = {}
    for f in gj["features"]:
        assert f["type"] == "Feature"
        by_role.setdefault(f["properties"]["role"], []).append(f)
    assert set(by_role) == {"free", "cell", "cutline"} if t.n_cutlines else {"free", "cell"}
    assert [f["properties"]["cell"] for f in by_role["cell"]] == list(range(t.n_cells))
    assert len(by_role.get("cutline", [])) == t.n_cutlines
    assert len(by_role["free"]) == t.n_components
    for f in by_role["free"] + by_role["cell"]:
        assert f["geometry"]["type"] == "Polygon"
        for ring in f["geometry"]["coordinates"]:
            assert len(ring) >= 4 and ring[0] == ring[-1]
    for f in by_role.get("cutline", []):
        e = f["properties"]["cutline"]
        assert f["geometry"]["type"] == "LineString"
        assert f["geometry"]["coordinates"] == t.corners[t.cutlines[e]].tolist()
        assert f["properties"]["cells"] == t.cutline_cells[e].tolist()


@pytest.mark.parametrize("make", SAMPLES.values(), ids=SAMPLES.keys())
def test_geojson_areas_and_orientation(make) -> None:
    """Exterior rings counter-clockwise, holes clockwise, and the cells tile the free space."""
    t = make()
    features = topology_to_geojson(t)["features"]
    free = [f["geometry"]["coordinates"] for f in features if f["properties"]["role"] == "free"]
    cells = [f["geometry"]["coordinates"] for f in features if f["properties"]["role"] == "cell"]
    for rings in free:
        assert shoelace(rings[0]) > 0
        assert all(shoelace(hole) < 0 for hole in rings[1:])
        assert len(rings) - 1 == t.component_holes[0]
    assert all(shoelace(rings[0]) > 0 for rings in cells)
    free_area = sum(shoelace(r) for rings in free for r in rings)
    assert sum(shoelace(rings[0]) for rings in cells) == pytest.approx(free_area)


def test_geojson_is_written_in_the_map_frame() -> None:
    """The local topology is exported in the map's frame; a mirroring frame (y up) reverses the
    rings so that shells stay counter-clockwise and holes clockwise."""
    t = square_with_hole()
    gj = topology_to_geojson(t, FLIP)
    box = FLIP.to_frame(t.bounds.reshape(2, 2))
    assert gj["bbox"] == [*box.min(axis=0).tolist(), *box.max(axis=0).tolist()]
    geometries = [f["geometry"] for f in gj["features"]]
    xy = np.array(
        [p for g in geometries if g["type"] == "Polygon" for r in g["coordinates"] for p in r]
        + [p for g in geometries if g["type"] == "LineString" for p in g["coordinates"]]
    )
    assert xy.min(axis=0).tolist() == gj["bbox"][:2] and xy.max(axis=0).tolist() == gj["bbox"][2:]
    for g in geometries:
        if g["type"] == "Polygon":
            assert shoelace(g["coordinates"][0]) > 0
            assert all(shoelace(h) < 0 for h in g["coordinates"][1:])


# ---------------------------------------------------------------- rendering


def map_area(image: np.ndarray, canvas: MapCanvas) -> np.ndarray:
    return image[: canvas.image.shape[0]]


def pixel_at(image: np.ndarray, canvas: MapCanvas, xy) -> tuple[int, ...]:
    x, y = np.round(canvas.to_image(np.asarray(xy, np.float64))).astype(int)
    return tuple(int(v) for v in image[y, x])


def test_render_without_raster_fits_the_bounds() -> None:
    t = square_with_hole()
    image = render_topology(t)
    canvas = MapCanvas.fit(t.bounds)
    h, w = canvas.image.shape[:2]
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    assert (w, h) == (600, 600)  # a 10-unit map is enlarged to the readable minimum
    assert image.shape[1] == w and image.shape[0] > h  # legend strip below the map
    assert pixel_at(image, canvas, (5, 5)) == OBSTACLE  # the hole
    tinted = pixel_at(image, canvas, (5, 1))  # inside a cell: neither plain free nor obstacle
    assert tinted not in (FREE, OBSTACLE)
    assert len(np.unique(map_area(image, canvas).reshape(-1, 3), axis=0)) > 3


def test_canvas_maps_image_pixels_back_to_the_map() -> None:
    canvas = MapCanvas.fit([0, 0, 1, 1], raster_shape=(40, 30), max_size=900)
    centres = canvas.pixel_centres()
    assert centres.shape == (*canvas.image.shape[:2], 2)
    np.testing.assert_allclose(canvas.to_image(centres)[5, 7], [7, 5], atol=1e-9)
    np.testing.assert_allclose(canvas.to_map(canvas.to_image([[1.0, 2.0]])), [[1.0, 2.0]])


@settings(max_examples=30, deadline=None)
@given(
    w=st.floats(1e-3, 1e6),
    aspect=st.floats(0.05, 20),
    max_size=st.integers(50, 3000),
)
def test_canvas_size_is_clamped(w: float, aspect: float, max_size: int) -> None:
    canvas = MapCanvas.fit([0, 0, w, w * aspect], max_size=max_size)
    width, height = canvas.size
    assert max(width, height) <= max_size
    assert max(width, height) >= min(600, max_size)
    assert abs(height / width - aspect) <= 2 / min(width, height) * max(aspect, 1) + 1e-9


def test_large_pixel_map_keeps_its_size_up_to_the_limit() -> None:
    assert MapCanvas.fit([0, 0, 1000, 800]).size == (1000, 800)
    assert MapCanvas.fit([0, 0, 4000, 1000], max_size=2000).size == (2000, 500)


def test_neighbouring_cells_get_different_colours() -> None:
    for t in (square_with_hole(), fan(30)):
        colours = cell_colours(t)
        assert colours.shape == (t.n_cells,)
        assert np.all((colours >= 0) & (colours < len(CELL_PALETTE)))
        assert np.all(colours[t.cutline_cells[:, 0]] != colours[t.cutline_cells[:, 1]])


def test_legend_wraps_long_entry_lists() -> None:
    image = np.zeros((100, 200, 3), np.uint8)
    short = add_legend(image, [("a", FREE)])
    long = add_legend(image, [(f"entry number {i}", FREE) for i in range(12)])
    assert short.shape[1] == long.shape[1] == 200
    assert 100 < short.shape[0] < long.shape[0]
    assert np.array_equal(long[:100], image)


def test_write_png_round_trips(tmp_path: Path) -> None:
    image = render_topology(fan(7), max_size=800)
    path = tmp_path / "map.png"
    write_png(path, image)
    assert np.array_equal(cv2.imread(str(path), cv2.IMREAD_COLOR), image)
    assert [p.name for p in tmp_path.iterdir()] == ["map.png"]


@pytest.mark.parametrize(
    "image", [np.zeros((0, 5, 3), np.uint8), np.zeros((4, 4), np.float32), np.zeros(5, np.uint8)]
)
def test_write_png_refuses_non_images(tmp_path: Path, image: np.ndarray) -> None:
    with pytest.raises(ValueError):
        write_png(tmp_path / "x.png", image)
    assert list(tmp_path.iterdir()) == []


def test_geojson_sorts_holes_between_outer_rings() -> None:
    """A component with two outer rings (not made by the dissection, but representable)."""
    t = topology_from_cells(
        [(0, 0), (2, 0), (2, 2), (0, 2), (10, 0), (20, 0), (20, 10), (10, 10)]
        + [(14, 4), (14, 6), (16, 6), (16, 4)],
        [[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]],
        [False, False, True],
        [[0, 1, 2, 3], [4, 5, 11, 8], [5, 6, 10, 11], [6, 7, 9, 10], [7, 4, 8, 9]],
    )
    (free,) = [f for f in topology_to_geojson(t)["features"] if f["properties"]["role"] == "free"]
    assert free["geometry"]["type"] == "MultiPolygon"
    first, second = free["geometry"]["coordinates"]
    assert len(first) == 1 and len(second) == 2
    assert second[1][0] == [14.0, 4.0]


REAL_MAPS = [
    MAPS / "real" / "turtlebot3_world" / "turtlebot3_world.yaml",
    data_file("movingai/dao/arena.map"),
]


@pytest.mark.parametrize("path", REAL_MAPS, ids=lambda p: p.name)
def test_real_map_export_and_render(path: Path) -> None:
    from cdt_cli.build import build_topology
    from cdt_cli.io.readers import read_source

    src = read_source(path)
    t, _, _ = build_topology(src)
    features = topology_to_geojson(t)["features"]
    free = [f["geometry"] for f in features if f["properties"]["role"] == "free"]
    cells = [f["geometry"]["coordinates"] for f in features if f["properties"]["role"] == "cell"]
    free_area = sum(shoelace(r) for g in free for rings in [g["coordinates"]] for r in rings)
    assert abs(sum(shoelace(rings[0]) for rings in cells)) == pytest.approx(abs(free_area))

    image = render_topology(t, occupied=src.occupied)
    canvas = MapCanvas.fit(t.bounds, raster_shape=src.occupied.shape)
    h, w = canvas.image.shape[:2]
    assert image.shape[1] == w and image.shape[0] > h
    # Pixels deep inside obstacles (5 x 5 blocked around them) are drawn as obstacle.
    blocked = cv2.erode(src.occupied.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    rows, cols = np.nonzero(blocked[2:-2, 2:-2])
    pick = np.random.default_rng(0).choice(len(rows), size=min(200, len(rows)), replace=False)
    xy = np.c_[cols[pick] + 2.5, rows[pick] + 2.5]  # the topology is in the pixel frame
    ij = np.round(canvas.to_image(xy)).astype(int)
    assert np.all(image[ij[:, 1], ij[:, 0]] == OBSTACLE)
