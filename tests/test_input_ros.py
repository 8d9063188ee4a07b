"""ROS map_server YAML maps: keys, image paths, world frame, overrides and bad YAML."""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from cdt_cli.errors import CdtError
from cdt_cli.io.readers import read_source

RES, OX, OY = 0.05, -10.0, -2.5


def grey_map(shape=(30, 40)) -> np.ndarray:
    """map_saver levels: a free room (254) with an occupied wall and an unknown patch (205)."""
    img = np.full(shape, 254, np.uint8)
    img[:, :3] = 0
    img[5:9, 10:20] = 205
    return img


def yaml_text(image_file: str, **over) -> str:
    keys = {
        "image": image_file,
        "resolution": RES,
        "origin": f"[{OX}, {OY}, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    keys.update(over)
    return "".join(f"{k}: {v}\n" for k, v in keys.items() if v is not None)


def make(tmp_path: Path, text: str | None = None, img: np.ndarray | None = None) -> Path:
    sub = tmp_path / "maps"
    sub.mkdir(exist_ok=True)
    assert cv2.imwrite(str(sub / "room.pgm"), grey_map() if img is None else img)
    (tmp_path / "room.yaml").write_text(yaml_text("maps/room.pgm") if text is None else text)
    return tmp_path / "room.yaml"


def test_reads_relative_image_in_world_frame(tmp_path):
    img = grey_map()
    src = read_source(make(tmp_path))
    assert src.kind == "ros" and src.frame.name == "world"
    np.testing.assert_array_equal(src.occupied, (img == 0) | (img == 205))
    h = img.shape[0]
    # Bottom-left image corner at the origin, top-right at origin + size * res.
    np.testing.assert_allclose(src.frame.to_frame(np.array([0.0, h])), [OX, OY], atol=1e-12)
    np.testing.assert_allclose(
        src.frame.to_frame(np.array([img.shape[1], 0.0])),
        [OX + img.shape[1] * RES, OY + h * RES],
        atol=1e-12,
    )
    assert src.frame.length_to_pixels(1.0) == pytest.approx(1 / RES)
    assert src.params == {
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "negate": False,
        "mode": "trinary",
        "unknown": "obstacle",
        "frame": "world",
    }


def test_hash_covers_yaml_and_image(tmp_path):
    path = make(tmp_path)
    first = read_source(path).sha256
    yaml_bytes = path.read_bytes()
    image_bytes = (tmp_path / "maps" / "room.pgm").read_bytes()
    assert first == hashlib.sha256(yaml_bytes + image_bytes).hexdigest()
    img = grey_map()
    img[20, 20] = 0
    make(tmp_path, img=img)
    assert read_source(path).sha256 != first


def test_pixel_frame_option(tmp_path):
    path = make(tmp_path)
    world, pixel = read_source(path), read_source(path, frame="pixel")
    assert pixel.frame.name == "pixel" and pixel.params["frame"] == "pixel"
    np.testing.assert_array_equal(world.occupied, pixel.occupied)
    pts = np.array([[1.5, 2.5], [30.0, 7.0]])
    np.testing.assert_array_equal(pixel.frame.to_frame(pts), pts)


def test_absolute_image_path(tmp_path):
    make(tmp_path)
    text = yaml_text(str((tmp_path / "maps" / "room.pgm").resolve()))
    other = tmp_path / "elsewhere"
    other.mkdir()
    (other / "abs.yaml").write_text(text)
    assert read_source(other / "abs.yaml").occupied.shape == grey_map().shape


def test_comment_block_and_no_final_newline(tmp_path):
    text = (
        "#" * 70 + "\n" + "# licence text\n" * 30 + "\n" + yaml_text("maps/room.pgm").rstrip("\n")
    )
    src = read_source(make(tmp_path, text))
    assert src.occupied.shape == grey_map().shape


def test_yaml_values_and_overrides(tmp_path):
    img = grey_map()
    # The YAML's negate applies; an option overrides it.
    path = make(tmp_path, yaml_text("maps/room.pgm", negate=1))
    src = read_source(path)
    assert src.params["negate"] is True
    np.testing.assert_array_equal(src.occupied, img != 0)
    assert read_source(path, negate=False).params["negate"] is False
    # The YAML's free_thresh: 205 (occ 0.196) is free below 0.25 ...
    path = make(tmp_path, yaml_text("maps/room.pgm", free_thresh=0.25))
    np.testing.assert_array_equal(read_source(path).occupied, img == 0)
    # ... and an option overrides it.
    src = read_source(path, free_thresh=0.1, unknown="obstacle")
    np.testing.assert_array_equal(src.occupied, (img == 0) | (img == 205))
    assert src.params["free_thresh"] == 0.1
    # A key the option replaces may be absent from the YAML.
    path = make(tmp_path, yaml_text("maps/room.pgm", occupied_thresh=None))
    assert read_source(path, occupied_thresh=0.7).params["occupied_thresh"] == 0.7


def test_exponent_without_dot(tmp_path):
    """PyYAML reads 5e-2 as a string; map_server (yaml-cpp) reads it as a number."""
    path = make(tmp_path, yaml_text("maps/room.pgm", resolution="5e-2", origin="[-1e1, 0, 0]"))
    src = read_source(path)
    np.testing.assert_allclose(src.frame.scale, (0.05, -0.05))
    assert src.frame.origin[0] == -10.0


def test_unknown_free(tmp_path):
    img = grey_map()
    src = read_source(make(tmp_path), unknown="free")
    np.testing.assert_array_equal(src.occupied, img == 0)


def test_modes(tmp_path):
    img = grey_map()
    img[0, 20] = 128  # occ 0.50: in between the thresholds
    # Trinary: unknown, here free; scale: partial occupancy (50 %), which blocks.
    for mode, want_blocked in (("trinary", False), ("scale", True)):
        path = make(tmp_path, yaml_text("maps/room.pgm", mode=mode), img=img)
        src = read_source(path, unknown="free")
        assert src.params["mode"] == mode
        assert bool(src.occupied[0, 20]) is want_blocked
    # Raw: the grey value is the occupancy percentage; 0 free, 1..100 occupied, above unknown.
    raw = np.full((6, 6), 0, np.uint8)
    raw[0, 0], raw[0, 1], raw[0, 2] = 50, 100, 254
    path = make(tmp_path, yaml_text("maps/room.pgm", mode="raw"), img=raw)
    src = read_source(path, unknown="free")
    assert src.occupied[0, :3].tolist() == [True, True, False]
    assert src.occupied.sum() == 2


@pytest.mark.parametrize("key", ["image", "resolution", "origin", "negate", "free_thresh"])
def test_missing_key_is_named(tmp_path, key):
    path = make(tmp_path, yaml_text("maps/room.pgm", **{key: None}))
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert key in str(e.value) and "room.yaml" in str(e.value)


def test_missing_image_is_named(tmp_path):
    path = make(tmp_path, yaml_text("maps/gone.pgm"))
    with pytest.raises(CdtError) as e:
        read_source(path)
    msg = str(e.value)
    assert "gone.pgm" in msg and "room.yaml" in msg and "\n" not in msg


def test_image_not_an_image(tmp_path):
    path = make(tmp_path)
    (tmp_path / "maps" / "room.pgm").write_bytes(b"version https://git-lfs.github.com/spec/v1\n")
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "room.pgm" in str(e.value)


@pytest.mark.parametrize(
    "over",
    [
        dict(resolution=".nan"),
        dict(resolution="nan"),
        dict(resolution="'-inf'"),
        dict(resolution=".inf"),
        dict(resolution="abc"),
        dict(resolution=0),
        dict(resolution=-0.05),
        dict(resolution="true"),
        dict(origin="[0, .nan, 0]"),
        dict(origin="[0, zero, 0]"),
        dict(origin="[0]"),
        dict(origin="5"),
        dict(negate=2),
        dict(negate="maybe"),
        dict(occupied_thresh=".nan"),
        dict(occupied_thresh=1.5),
        dict(free_thresh=0.7),
        dict(free_thresh="low"),
        dict(mode="binary"),
        dict(image="[1, 2]"),
    ],
)
def test_bad_values(tmp_path, over):
    path = make(tmp_path, yaml_text("maps/room.pgm", **over))
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "room.yaml" in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("text", ["image: [unclosed\n", "- just\n- a list\n", "", "42\n"])
def test_not_a_map_yaml(tmp_path, text):
    path = make(tmp_path, text)
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "room.yaml" in str(e.value)


@pytest.mark.parametrize(
    "kwargs", [dict(frame="geojson"), dict(unknown="nope"), dict(occupied_thresh=2.0)]
)
def test_bad_options(tmp_path, kwargs):
    with pytest.raises(CdtError):
        read_source(make(tmp_path), **kwargs)


def test_all_free_map(tmp_path):
    path = make(tmp_path, img=np.full((5, 5), 254, np.uint8))
    with pytest.raises(CdtError, match="--negate"):
        read_source(path)
