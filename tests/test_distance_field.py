"""Exact distance fields: GetGoal's value at every pixel centre, inf where unreachable, files."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import run_cli

from cdt_cli.api import build_map
from cdt_cli.errors import CdtError
from cdt_cli.planning.field import distance_field, grid_centres, map_grid

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "maps"
TASKS = json.loads((MAPS / "tasks.json").read_text())
BUNDLED = {
    "cluttered": MAPS / "cluttered.png",
    "maze": MAPS / "maze.png",
    "trap": MAPS / "trap.png",
    "depot (ROS, world frame)": MAPS / "real" / "nav2_depot" / "depot.yaml",
    "turtlebot3 (ROS, world frame)": MAPS / "real" / "turtlebot3_world" / "turtlebot3_world.yaml",
}


def _start(m, name: str) -> tuple[float, float]:
    """The map's task start, or the centre of its largest cell (a free point in any frame)."""
    for task in TASKS.values():
        if MAPS / task["image"] == BUNDLED.get(name):
            return tuple(task["start"])
    t = m.topology
    big = int(np.argmax([abs(_area(t.cell_polygon(i))) for i in range(t.n_cells)]))
    return tuple(m.to_user(t.cell_polygon(big).mean(axis=0)).tolist())


def _area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.fixture(scope="module", params=list(BUNDLED), ids=list(BUNDLED))
def planned(request):
    m = build_map(BUNDLED[request.param])
    init = m.set_init(_start(m, request.param))
    return init, distance_field(init, dtype=np.float64)


def _local_centres(m, rows, cols, **grid_args) -> np.ndarray:
    xs, ys = grid_centres(map_grid(m, **grid_args))
    return np.column_stack([xs[cols], ys[rows]])


def _centres(m, rows, cols, **grid_args) -> np.ndarray:
    """Grid pixel centres in the map's frame (as a user would ask for them)."""
    return m.to_user(_local_centres(m, rows, cols, **grid_args))


def test_field_equals_get_goal_on_random_pixels(planned) -> None:
    init, field = planned
    m = init.map
    assert field.shape == tuple(m.meta["raster_shape"])
    rng = np.random.default_rng(7)
    reached = np.argwhere(np.isfinite(field))
    assert len(reached) > 100
    pick = reached[rng.integers(0, len(reached), 300)]
    rows = np.r_[rng.integers(0, field.shape[0], 200), pick[:, 0]]
    cols = np.r_[rng.integers(0, field.shape[1], 200), pick[:, 1]]
    ref = np.array([init.get_goal(p).length for p in _centres(m, rows, cols)])
    got = field[rows, cols]
    assert np.array_equal(np.isfinite(got), np.isfinite(ref))
    fin = np.isfinite(ref)
    np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-9, atol=0)


def test_obstacles_are_inf_and_float32_is_the_rounded_field(planned) -> None:
    init, field = planned
    m = init.map
    rng = np.random.default_rng(11)
    rows, cols = rng.integers(0, field.shape[0], 20000), rng.integers(0, field.shape[1], 20000)
    cells = m.locate_local(_local_centres(m, rows, cols))
    assert (cells < 0).any()
    assert np.isinf(field[rows, cols][cells < 0]).all()
    f32 = distance_field(init)
    assert f32.dtype == np.float32
    assert np.array_equal(f32, field.astype(np.float32))


def test_finer_grid_matches_get_goal() -> None:
    m = build_map(MAPS / "real" / "nav2_depot" / "depot.yaml")
    init = m.set_init(_start(m, "depot (ROS, world frame)"))
    field = distance_field(init, scale=2.5, dtype=np.float64)
    h, w = m.meta["raster_shape"]
    assert field.shape == (round(h * 2.5), round(w * 2.5))
    rng = np.random.default_rng(3)
    rows, cols = rng.integers(0, field.shape[0], 300), rng.integers(0, field.shape[1], 300)
    pts = _centres(m, rows, cols, scale=2.5)
    ref = np.array([init.get_goal(p).length for p in pts])
    got = field[rows, cols]
    assert np.array_equal(np.isfinite(got), np.isfinite(ref))
    np.testing.assert_allclose(got[np.isfinite(ref)], ref[np.isfinite(ref)], rtol=1e-9)


def _rooms(tmp: Path) -> Path:
    """Two rooms that a full-height wall keeps apart, a pillar in the left one."""
    img = np.full((40, 70), 255, np.uint8)
    img[:, 33:37] = 0
    img[12:20, 10:16] = 0
    path = tmp / "rooms.png"
    cv2.imwrite(str(path), img)
    return path


def test_unreachable_component_is_inf(tmp_path: Path) -> None:
    m = build_map(_rooms(tmp_path), simplify=0)
    field = distance_field(m.set_init((3.0, 30.0)))
    assert np.isinf(field[12:20, 10:16]).all() and np.isinf(field[:, 33:]).all()
    assert np.isfinite(field[:, :10]).all()
    # start in the right room: the left room becomes unreachable instead
    other = distance_field(m.set_init((60.0, 5.0)))
    assert np.isinf(other[:, :37]).all() and np.isfinite(other[:, 37:]).all()


def test_bad_scale_and_shape_are_cdt_errors(tmp_path: Path) -> None:
    m = build_map(_rooms(tmp_path))
    init = m.set_init((3.0, 3.0))
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(CdtError, match="scale"):
            distance_field(init, scale=bad)
    with pytest.raises(CdtError, match="shape"):
        distance_field(init, shape=(0, 5))


# ---------------------------------------------------------------- command line


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("field")
    src = _rooms(tmp)
    assert run_cli("build-map", src, "-o", tmp / "rooms.cdtmap", "-q")[0] == 0
    code, _, err = run_cli(
        "set-init", tmp / "rooms.cdtmap", "--start", 3, 30, "-o", tmp / "r.cdtinit"
    )
    assert code == 0, err
    return tmp, tmp / "r.cdtinit"


def test_npy_round_trips_exactly(files) -> None:
    tmp, init_file = files
    code, out, err = run_cli("distance-field", init_file, "-o", tmp / "f.npy")
    assert code == 0, err
    from cdt_cli.api import load_init

    expected = distance_field(load_init(init_file))
    got = np.load(tmp / "f.npy")
    assert got.dtype == np.float32 and np.array_equal(got, expected)


def test_tiff_is_float32_with_inf(files) -> None:
    tmp, init_file = files
    for name in ("f.tiff", "f.tif"):
        code, _, err = run_cli("distance-field", init_file, "-o", tmp / name, "--scale", "2")
        assert code == 0, err
        got = cv2.imread(str(tmp / name), cv2.IMREAD_UNCHANGED)
        from cdt_cli.api import load_init

        expected = distance_field(load_init(init_file), scale=2)
        assert got.dtype == np.float32 and got.shape == (80, 140)
        assert np.array_equal(got, expected)
        assert np.isinf(got).any() and np.isfinite(got).any()


def test_png_heatmap_is_sized_for_people(files) -> None:
    tmp, init_file = files
    code, out, err = run_cli("distance-field", init_file, "-o", tmp / "f.png")
    assert code == 0, err
    img = cv2.imread(str(tmp / "f.png"))
    assert img.shape[1] == 600  # a 70 px raster is enlarged to be readable
    assert img.shape[0] > round(600 * 40 / 70)  # legend and colour bar below the map


@pytest.mark.parametrize(
    "args, word",
    [
        (["-o", "{tmp}/f.jpg"], ".npy"),
        (["-o", "{tmp}/missing/f.npy"], "folder"),
        (["-o", "{tmp}/f.npy", "--scale", "0"], "scale"),
        (["-o", "{tmp}/f.npy", "--scale", "-2"], "scale"),
        (["-o", "{tmp}/f.npy", "--map", "{tmp}/nope.cdtmap"], "nope"),
    ],
)
def test_bad_input_is_one_line_exit_2_no_output(files, args, word) -> None:
    tmp, init_file = files
    args = [a.format(tmp=tmp) for a in args]
    before = set(tmp.rglob("*"))
    code, out, err = run_cli("distance-field", init_file, *args)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and word in err
    assert set(tmp.rglob("*")) == before


def test_missing_or_wrong_init_file_is_exit_2(files) -> None:
    tmp, _ = files
    code, _, err = run_cli("distance-field", tmp / "absent.cdtinit", "-o", tmp / "x.npy")
    assert code == 2 and "absent.cdtinit" in err and len(err.strip().splitlines()) == 1
    code, _, err = run_cli("distance-field", tmp / "rooms.cdtmap", "-o", tmp / "x.npy")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert not (tmp / "x.npy").exists()


def _geojson(tmp: Path) -> Path:
    """A 40 x 25 world with negative coordinates and two obstacles, no raster."""

    def ring(x0, y0, x1, y1):
        return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]

    features = [
        ("boundary", ring(-20.0, -5.0, 20.0, 20.0)),
        ("obstacle", ring(-5.0, 0.0, 0.0, 15.0)),
        ("obstacle", ring(6.5, 4.0, 9.0, 20.0)),
    ]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": r},
                "geometry": {"type": "Polygon", "coordinates": c},
            }
            for r, c in features
        ],
    }
    path = tmp / "world.geojson"
    path.write_text(json.dumps(doc))
    return path


def test_geojson_map_grid_covers_its_bounds(tmp_path: Path) -> None:
    m = build_map(_geojson(tmp_path))
    init = m.set_init((-15.0, 10.0))
    field = distance_field(init, scale=2, dtype=np.float64)
    assert field.shape == (50, 80)  # 25 x 40 units, two cells per unit
    rows, cols = np.indices(field.shape).reshape(2, -1)
    pts = _centres(m, rows, cols, scale=2)
    assert pts[:, 0].min() == -19.75 and pts[:, 1].max() == 19.75
    ref = init.distances(pts).reshape(field.shape)
    assert np.array_equal(np.isfinite(field), np.isfinite(ref))
    np.testing.assert_allclose(field[np.isfinite(ref)], ref[np.isfinite(ref)], rtol=1e-9)


def test_map_option_finds_a_moved_map(tmp_path: Path) -> None:
    src = _rooms(tmp_path)
    assert run_cli("build-map", src, "-o", tmp_path / "a.cdtmap", "-q")[0] == 0
    init_file = tmp_path / "a.cdtinit"
    assert run_cli("set-init", tmp_path / "a.cdtmap", "--start", 3, 3, "-o", init_file)[0] == 0
    moved = tmp_path / "moved.cdtmap"
    (tmp_path / "a.cdtmap").rename(moved)
    code, _, err = run_cli("distance-field", init_file, "-o", tmp_path / "f.npy")
    assert code == 2 and "--map" in err and not (tmp_path / "f.npy").exists()
    code, _, err = run_cli("distance-field", init_file, "-o", tmp_path / "f.npy", "--map", moved)
    assert code == 0, err
    from cdt_cli.api import load_init

    expected = distance_field(load_init(init_file, map_path=moved))
    assert np.array_equal(np.load(tmp_path / "f.npy"), expected)


def test_pixel_centres_a_hair_inside_an_obstacle_are_inf(tmp_path: Path) -> None:
    """An obstacle edge 1e-9 past a pixel centre puts that centre in the obstacle (inf), one
    1e-9 short of it leaves the centre free: decided exactly, as GetGoal decides it."""

    def ring(x0, y0, x1, y1):
        return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]

    def feat(role, coords):
        props = {"role": role}
        return {
            "type": "Feature",
            "properties": props,
            "geometry": {"type": "Polygon", "coordinates": coords},
        }

    doc = {
        "type": "FeatureCollection",
        "features": [
            feat("boundary", ring(0, 0, 600, 600)),
            feat("obstacle", ring(300, 100, 400.5 + 1e-9, 200)),  # holds the centre (400.5, 150.5)
            feat("obstacle", ring(100.5 + 1e-9, 100, 200, 200)),  # misses the centre (100.5, 150.5)
        ],
    }
    path = tmp_path / "hair.geojson"
    path.write_text(json.dumps(doc))
    m = build_map(path)
    init = m.set_init((50.0, 50.0))
    field = distance_field(init, dtype=np.float64)
    assert np.isinf(field[150, 400])  # row 150, column 400: the centre (400.5, 150.5)
    assert not init.get_goal((400.5, 150.5)).reachable
    assert np.isfinite(field[150, 100])
    assert field[150, 100] == pytest.approx(init.get_goal((100.5, 150.5)).length, rel=1e-12)
