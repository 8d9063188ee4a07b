"""Image maps in every supported container, depth and channel layout, and their bad inputs."""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np
import pytest

from cdt_cli.errors import CdtError
from cdt_cli.io.readers import read_source

FREE, OCCUPIED, UNKNOWN = 254, 0, 160  # occ = 0.37: unknown at the default thresholds


def layout(seed: int = 0, shape=(24, 32)) -> np.ndarray:
    """A random 4x4-block map of the three map_saver levels, with each level present."""
    rng = np.random.default_rng(seed)
    blocks = rng.choice([FREE, OCCUPIED, UNKNOWN], size=(shape[0] // 4, shape[1] // 4))
    blocks.flat[:3] = [FREE, OCCUPIED, UNKNOWN]
    return np.kron(blocks, np.ones((4, 4), int)).astype(np.uint8)


def expected(grey: np.ndarray, unknown: str = "obstacle") -> np.ndarray:
    return (grey == OCCUPIED) | ((grey == UNKNOWN) & (unknown == "obstacle"))


def write(path: Path, image: np.ndarray) -> Path:
    assert cv2.imwrite(str(path), image)
    return path


@pytest.mark.parametrize("ext", ["png", "pgm", "bmp", "tif"])
def test_grey_containers(tmp_path, ext):
    grey = layout()
    src = read_source(write(tmp_path / f"m.{ext}", grey))
    assert src.kind == "image" and src.frame.name == "pixel"
    assert src.free_space is None
    np.testing.assert_array_equal(src.occupied, expected(grey))
    assert src.sha256 == hashlib.sha256((tmp_path / f"m.{ext}").read_bytes()).hexdigest()
    assert src.params == {
        "occupied_thresh": 0.65,
        "free_thresh": 0.25,
        "negate": False,
        "mode": "trinary",
        "unknown": "obstacle",
        "frame": "pixel",
    }


def test_jpeg_blocks(tmp_path):
    """JPEG is lossy: check the block centres, where compression leaves the level intact."""
    grey = np.kron(layout(shape=(64, 64)), np.ones((2, 2), np.uint8))
    src = read_source(write(tmp_path / "m.jpg", grey))
    np.testing.assert_array_equal(src.occupied[4::8, 4::8], expected(grey)[4::8, 4::8])


@pytest.mark.parametrize("ext", ["png", "tif"])
def test_sixteen_bit_matches_eight_bit(tmp_path, ext):
    grey = layout(1)
    src = read_source(write(tmp_path / f"m16.{ext}", grey.astype(np.uint16) * 257))
    np.testing.assert_array_equal(src.occupied, expected(grey))


def test_colour_and_alpha(tmp_path):
    grey = layout(2)
    bgr = np.repeat(grey[:, :, None], 3, axis=2)
    src = read_source(write(tmp_path / "rgb.png", bgr))
    np.testing.assert_array_equal(src.occupied, expected(grey))
    # Opaque alpha changes nothing; a transparent free pixel is no longer free.
    alpha = np.full(grey.shape, 255, np.uint8)
    alpha[0, 0] = 0
    bgra = np.dstack([bgr, alpha])
    src = read_source(write(tmp_path / "rgba.png", bgra))
    want = expected(grey)
    want[0, 0] = True
    np.testing.assert_array_equal(src.occupied, want)


def test_colour_mean(tmp_path):
    """Shade is the mean of the channels: pure red, green or blue are all dark (occupied)."""
    img = np.full((4, 6, 3), 255, np.uint8)
    img[0, 0] = [0, 0, 255]
    img[0, 1] = [0, 255, 0]
    img[0, 2] = [255, 0, 0]
    img[1, 0] = [255, 255, 200]  # nearly white: free
    src = read_source(write(tmp_path / "c.png", img))
    assert src.occupied[0, :3].all()
    assert not src.occupied[1:].any()


def test_options(tmp_path):
    grey = layout(3)
    path = write(tmp_path / "m.png", grey)
    src = read_source(path, unknown="free")
    np.testing.assert_array_equal(src.occupied, expected(grey, "free"))
    assert src.params["unknown"] == "free"
    # Raising free_thresh above 1 - 160/255 turns the unknown grey free.
    src = read_source(path, free_thresh=0.4)
    np.testing.assert_array_equal(src.occupied, expected(grey, "free"))
    # negate swaps black and white; 160 stays unknown (occ = 0.63).
    src = read_source(path, negate=True)
    np.testing.assert_array_equal(src.occupied, grey != OCCUPIED)
    assert src.params["negate"] is True
    src = read_source(path, negate=True, unknown="free")
    np.testing.assert_array_equal(src.occupied, grey == FREE)
    # A lower occupied_thresh makes it occupied.
    src = read_source(path, occupied_thresh=0.3, free_thresh=0.1, unknown="free")
    np.testing.assert_array_equal(src.occupied, grey != FREE)


def test_content_detection_without_extension(tmp_path):
    grey = layout(4)
    path = write(tmp_path / "m.png", grey)
    plain = path.rename(tmp_path / "mapfile")
    np.testing.assert_array_equal(read_source(plain).occupied, expected(grey))


def one_line(exc: pytest.ExceptionInfo) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_missing_file(tmp_path):
    with pytest.raises(CdtError) as e:
        read_source(tmp_path / "nope.png")
    assert "nope.png" in one_line(e) and "no such file" in one_line(e)


def test_directory(tmp_path):
    with pytest.raises(CdtError) as e:
        read_source(tmp_path)
    assert str(tmp_path) in one_line(e)


@pytest.mark.parametrize("content", [b"", b"hello, this is not an image", b"\x89PNG\r\n\x1a\n"])
def test_not_an_image(tmp_path, content):
    path = tmp_path / "bad.png"
    path.write_bytes(content)
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "bad.png" in one_line(e) and "image" in one_line(e)


def test_float_tiff_rejected(tmp_path):
    path = write(tmp_path / "f.tif", np.random.default_rng(0).random((8, 8)).astype(np.float32))
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "float32" in one_line(e)


@pytest.mark.parametrize("level", [OCCUPIED, UNKNOWN])
def test_no_free_space(tmp_path, level):
    path = write(tmp_path / "all.png", np.full((8, 8), level, np.uint8))
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "no free space" in one_line(e) and "all.png" in one_line(e)


def test_all_free_suggests_negate(tmp_path):
    path = write(tmp_path / "white.png", np.full((8, 8), 255, np.uint8))
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "--negate" in one_line(e)
    # With --negate the same image is all obstacle: that is the other error.
    with pytest.raises(CdtError, match="no free space"):
        read_source(path, negate=True)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(occupied_thresh=1.2),
        dict(free_thresh=-0.5),
        dict(free_thresh=0.7),
        dict(occupied_thresh=float("inf")),
        dict(unknown="ignore"),
        dict(frame="world"),
        dict(frame="geojson"),
    ],
)
def test_bad_options(tmp_path, kwargs):
    path = write(tmp_path / "m.png", layout())
    with pytest.raises(CdtError) as e:
        read_source(path, **kwargs)
    assert "m.png" in one_line(e)
