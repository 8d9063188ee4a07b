"""Plan overlays on a map picture: start, encoding-set pieces, optimal paths, distance heatmap."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import error_line, run_cli

from cdt_cli.api import build_map
from cdt_cli.io.render import (
    GOAL,
    PATH,
    canvas_field,
    distance_colours,
    draw_distance,
    draw_free_space,
    iso_lines,
    nice_step,
    piece_segments,
    plan_canvas,
    render_distance_field,
    render_plan,
    root_colour,
)

GOALS = [(110.0, 70.0), (8.0, 75.0), (112.0, 6.0)]


def _map_png(tmp: Path) -> Path:
    """120 x 80 pixels: a block in the middle, a bar on the right, free border."""
    img = np.full((80, 120), 255, np.uint8)
    img[25:55, 40:70] = 0
    img[10:70, 90:95] = 0
    path = tmp / "blocks.png"
    cv2.imwrite(str(path), img)
    return path


@pytest.fixture(scope="module")
def init(tmp_path_factory):
    m = build_map(_map_png(tmp_path_factory.mktemp("overlay")))
    return m.set_init((10.0, 10.0))


def _along(path: np.ndarray, canvas) -> np.ndarray:
    """Image pixels well inside each segment of a path (away from its markers)."""
    pts = []
    for p, q in zip(path[:-1], path[1:], strict=True):
        for s in np.linspace(0.15, 0.85, 25):
            pts.append(p + s * (q - p))
    return np.round(canvas.to_image(np.array(pts))).astype(int)


def test_plan_picture_is_sized_to_the_map_with_a_legend(init) -> None:
    canvas = plan_canvas(init)
    w, h = canvas.size
    assert (w, h) == (600, 400)  # a 120 x 80 raster enlarged to be readable, aspect kept
    img = render_plan(init, goals=init.get_goals(GOALS))
    assert img.shape[1] == w and img.shape[0] > h and img.dtype == np.uint8
    assert (img[h:] == 255).mean() > 0.5  # the legend strip is light


def test_paths_are_drawn_where_the_paths_are(init) -> None:
    results = init.get_goals(GOALS)
    assert all(r.reachable for r in results)
    canvas = plan_canvas(init)
    img = render_plan(init, goals=results)
    for r in results:
        ij = _along(r.path, canvas)
        hit = (img[ij[:, 1], ij[:, 0]] == PATH).all(axis=1)
        assert hit.mean() > 0.95, r.goal
    bare = render_plan(init)
    ij = np.concatenate([_along(r.path, canvas) for r in results])
    assert ((bare[ij[:, 1], ij[:, 0]] == PATH).all(axis=1)).mean() < 0.05


def test_pieces_are_drawn_in_their_root_colour(init) -> None:
    canvas = plan_canvas(init)
    img = render_plan(init)
    segs, roots = piece_segments(init.map.topology, init)
    length = np.hypot(*(segs[:, 1] - segs[:, 0]).T)
    long = np.flatnonzero(length > 12)
    assert len(long)
    mids = np.round(canvas.to_image(segs[long].mean(axis=1))).astype(int)
    colours = np.array([root_colour(int(r)) for r in roots[long]])
    near = np.abs(img[mids[:, 1], mids[:, 0]].astype(int) - colours).max(axis=1) <= 40
    assert near.mean() > 0.8


def test_heatmap_colours_follow_the_exact_field(init) -> None:
    canvas = plan_canvas(init)
    draw_free_space(canvas, init.map.topology)
    field = canvas_field(canvas, init)
    vmax, step = draw_distance(canvas, field)
    assert vmax >= np.nanmax(field[np.isfinite(field)]) and step == nice_step(vmax)
    plain = np.isfinite(field) & ~iso_lines(field, step)
    expected = distance_colours(field, vmax)
    assert np.array_equal(canvas.image[plain], expected[plain])
    # the field itself is GetGoal's at the canvas pixels
    centres = canvas.pixel_centres()
    rng = np.random.default_rng(5)
    ij = np.argwhere(np.isfinite(field))[rng.integers(0, plain.sum(), 100)]
    ref = [init.get_goal(centres[i, j]).length for i, j in ij]
    np.testing.assert_allclose(field[ij[:, 0], ij[:, 1]], ref, rtol=1e-9)


def test_distance_plan_and_field_picture(init) -> None:
    w, h = plan_canvas(init).size
    img = render_plan(init, goals=init.get_goals(GOALS[:1]), distance=True)
    assert img.shape[1] == w and img.shape[0] > h + 60  # legend and colour bar
    big = render_distance_field(init, scale=8)
    assert big.shape[1] == 960  # 120 raster pixels x 8


def test_iso_lines_sit_on_round_values() -> None:
    field = np.tile(np.arange(50, dtype=np.float64), (4, 1))
    field[0, 0] = np.inf
    lines = iso_lines(field, 10.0)
    assert set(np.flatnonzero(lines[1]).tolist()) == {9, 19, 29, 39}
    assert not lines[0, 0]


@pytest.mark.parametrize("span", [0.37, 7.0, 55.0, 740.0, 12345.0])
def test_nice_step_is_round_and_gives_a_few_lines(span: float) -> None:
    step = nice_step(span)
    mantissa = step / 10 ** np.floor(np.log10(step))
    assert min(abs(mantissa - m) for m in (1, 2, 5, 10)) < 1e-9
    assert 3 <= span / step <= 8


# ---------------------------------------------------------------- command line


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> tuple[Path, Path, Path]:
    tmp = tmp_path_factory.mktemp("render_cli")
    src = _map_png(tmp)
    assert run_cli("build-map", src, "-o", tmp / "b.cdtmap", "-q")[0] == 0
    code, _, err = run_cli("set-init", tmp / "b.cdtmap", "--start", 10, 10, "-o", tmp / "b.cdtinit")
    assert code == 0, err
    return tmp, tmp / "b.cdtmap", tmp / "b.cdtinit"


def test_cli_overlays_write_pictures(files) -> None:
    tmp, map_file, init_file = files
    goal_args = ["--goal", "110", "70", "--goal", "8", "75"]
    for extra in ([], goal_args, [*goal_args, "--distance"]):
        out = tmp / "plan.png"
        code, stdout, err = run_cli("render", map_file, "-o", out, "--init", init_file, *extra)
        assert code == 0, err
        img = cv2.imread(str(out))
        assert img.shape[1] == 600 and img.shape[0] > 400


@pytest.mark.parametrize(
    "extra, word",
    [
        (["--goal", "110", "70"], "--init"),
        (["--distance"], "--init"),
        (["--init", "{init}", "--goal", "110"], "requires 2 arguments"),
        (["--init", "{init}", "--goal", "60", "40"], "obstacle"),
        (["--init", "{init}", "--goal", "500", "40"], "outside"),
        (["--init", "{init}", "--goal", "x", "40"], "--goal"),
        (["--init", "{tmp}/none.cdtinit"], "none.cdtinit"),
    ],
)
def test_cli_bad_overlay_input_is_one_line_exit_2(files, extra, word) -> None:
    tmp, map_file, init_file = files
    extra = [e.format(init=init_file, tmp=tmp) for e in extra]
    out = tmp / "bad.png"
    code, _, err = run_cli("render", map_file, "-o", out, *extra)
    assert word in error_line(code, err)
    assert not out.exists()


def test_cli_init_of_another_map_is_rejected(files, tmp_path: Path) -> None:
    tmp, _, init_file = files
    img = np.full((30, 30), 255, np.uint8)
    img[10:20, 10:20] = 0
    cv2.imwrite(str(tmp_path / "other.png"), img)
    assert run_cli("build-map", tmp_path / "other.png", "-o", tmp_path / "o.cdtmap", "-q")[0] == 0
    code, _, err = run_cli(
        "render", tmp_path / "o.cdtmap", "-o", tmp_path / "x.png", "--init", init_file
    )
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.png").exists()


def test_world_frame_canvas_field_is_get_goal_at_its_pixels(tmp_path: Path) -> None:
    """A ROS map (y up, metres, offset origin): the heatmap samples the right places."""
    _map_png(tmp_path)
    (tmp_path / "blocks.yaml").write_text(
        "image: blocks.png\nresolution: 0.05\norigin: [-2.0, 1.5, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    m = build_map(tmp_path / "blocks.yaml")
    assert m.frame.name == "world"
    init = m.set_init((-1.5, 4.5))
    canvas = plan_canvas(init)
    field = canvas_field(canvas, init)
    centres = m.to_user(canvas.pixel_centres())  # the canvas is in the map's pixel frame
    rng = np.random.default_rng(9)
    ij = np.argwhere(np.isfinite(field))[rng.integers(0, np.isfinite(field).sum(), 150)]
    ref = [init.get_goal(centres[i, j]).length for i, j in ij]
    np.testing.assert_allclose(field[ij[:, 0], ij[:, 1]], ref, rtol=1e-9)
    # the start (0.5 m right of the origin, 1 m below the top edge: y points up) is at
    # raster pixel (10, 20), so in the picture 5 times larger at (50, 100) minus half a pixel
    sx, sy = canvas.to_image(m.to_local(np.array(init.start)))
    assert canvas.scale == 5 and (sx, sy) == pytest.approx((49.5, 99.5))
    assert field[round(sy), round(sx)] < 0.05


def test_unreachable_goal_is_a_cross_without_a_path(tmp_path: Path) -> None:
    img = np.full((40, 60), 255, np.uint8)
    img[:, 28:32] = 0  # a wall from top to bottom: two rooms
    cv2.imwrite(str(tmp_path / "rooms.png"), img)
    init = build_map(tmp_path / "rooms.png").set_init((5.0, 5.0))
    (far,) = init.get_goals([(50.0, 30.0)])
    assert not far.reachable and far.path is None
    canvas = plan_canvas(init)
    picture = render_plan(init, goals=[far])
    x, y = np.round(canvas.to_image(np.array(far.goal))).astype(int)
    k = canvas.mark // 2
    for dx, dy in ((0, 0), (k, k), (-k, k), (k, -k), (-k, -k)):  # on both strokes
        assert (picture[y + dy, x + dx] == GOAL).all()
    assert not (picture[y, x + 2 * k + 3] == GOAL).all()  # beside the cross: background
