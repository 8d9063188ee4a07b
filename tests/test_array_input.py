"""build_map(array): a bool array (True = blocked) or a uint8 / uint16 occupancy image gives
the same map as the image file of the same pixels; a world frame places it like a ROS map."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import cdt_cli
from cdt_cli.errors import CdtError


def _pixels(seed: int = 0) -> np.ndarray:
    """A 30 x 44 trinary occupancy image: free 254, occupied 0, some unknown 205."""
    rng = np.random.default_rng(seed)
    img = np.full((30, 44), 254, np.uint8)
    img[rng.random(img.shape) < 0.12] = 0
    img[3:27, 21] = 0
    img[10:14, 30:34] = 205
    return img


def _goals(m, n: int = 300, seed: int = 1) -> np.ndarray:
    b = np.asarray(m.user_bounds)
    pts = np.random.default_rng(seed).uniform(b[:2], b[2:], (4 * n, 2))
    return pts[m.locate(pts) >= 0][:n]


def _same_answers(a, b, start, goals) -> tuple[np.ndarray, np.ndarray]:
    """Distances from ``start`` to ``goals`` on map a and on map b."""
    return a.set_init(tuple(start)).distances(goals), b.set_init(tuple(start)).distances(goals)


def test_bool_array_equals_the_image_file(tmp_path):
    img = _pixels()
    blocked = img < 128
    cv2.imwrite(str(tmp_path / "m.png"), np.where(blocked, 0, 254).astype(np.uint8))
    from_file = cdt_cli.build_map(tmp_path / "m.png")
    from_array = cdt_cli.build_map(blocked)
    assert from_array.meta["source"]["kind"] == "array"
    goals = _goals(from_file)
    da, db = _same_answers(from_file, from_array, goals[0], goals[1:])
    assert np.array_equal(da, db)
    assert np.isfinite(da).any()


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
def test_grey_array_equals_the_image_file(tmp_path, dtype):
    img = _pixels(2).astype(dtype)
    if dtype == np.uint16:
        img = img.astype(np.uint32) * 257  # the same shades on 16 bits
        img = img.astype(np.uint16)
    cv2.imwrite(str(tmp_path / "m.png"), img)
    for kwargs in ({}, {"unknown": "free"}, {"occupied_thresh": 0.9, "free_thresh": 0.1}):
        from_file = cdt_cli.build_map(tmp_path / "m.png", **kwargs)
        from_array = cdt_cli.build_map(img, **kwargs)
        assert np.array_equal(from_file.topology.corners, from_array.topology.corners)
        goals = _goals(from_file, 100)
        da, db = _same_answers(from_file, from_array, goals[0], goals[1:])
        assert np.array_equal(da, db)


def test_world_frame_places_the_array_like_a_ros_map(tmp_path):
    img = _pixels(3)
    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [-3.5, 12.25, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    ros = cdt_cli.build_map(tmp_path / "m.yaml")
    arr = cdt_cli.build_map(img, frame={"origin": (-3.5, 12.25), "resolution": 0.05})
    assert arr.frame == ros.frame
    goals = _goals(ros)
    da, db = _same_answers(ros, arr, goals[0], goals[1:])
    assert np.array_equal(da, db)
    assert np.isfinite(da).any()


@pytest.mark.parametrize(
    "array, message",
    [
        (np.zeros((5, 5), np.float64), "bool .* or uint8"),
        (np.zeros(7, bool), "must be \\(H, W\\)"),
        (np.ones((6, 6), bool), "no free space"),
        (np.zeros((0, 4), bool), "must not be empty"),
    ],
)
def test_bad_arrays_are_refused(array, message):
    with pytest.raises(CdtError, match=message):
        cdt_cli.build_map(array)


def test_bad_frames_and_options_are_refused():
    blocked = _pixels() < 128
    with pytest.raises(CdtError, match="resolution positive"):
        cdt_cli.build_map(blocked, frame={"origin": (0, 0), "resolution": -1})
    with pytest.raises(CdtError, match="frame of an array map"):
        cdt_cli.build_map(blocked, frame="world")
    with pytest.raises(CdtError, match="negate apply to grey arrays"):
        cdt_cli.build_map(blocked, negate=True)


def test_init_distance_field_matches_get_goal():
    blocked = _pixels(4) < 128
    m = cdt_cli.build_map(blocked, frame={"origin": (1.0, 2.0), "resolution": 0.5})
    goals = _goals(m, 5)
    init = m.set_init(tuple(goals[0]))
    field = init.distance_field(dtype=np.float64)
    grid = init.field_grid()
    assert field.shape == tuple(grid["shape"]) == blocked.shape
    rows, cols = np.nonzero(np.isfinite(field))
    pick = np.random.default_rng(0).choice(len(rows), 40, replace=False)
    r, c = rows[pick], cols[pick]
    (ox, oy), (sx, sy) = grid["origin"], grid["step"]
    centres = np.column_stack([ox + (c + 0.5) * sx, oy + (r + 0.5) * sy])
    assert np.allclose(field[r, c], init.distances(centres), rtol=1e-12)
    assert np.isinf(field[blocked]).all()
