"""Every real map in tests/data reads to a sane mask (or fails cleanly, naming why)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from data_paths import DATA, data_files

from cdt_cli.errors import CdtError
from cdt_cli.io.readers import read_source

YAMLS = data_files("*.yaml")
GRIDS = data_files("*.map")
AUTHORS = data_files("authors/**/*.png")

# Start and goals of the authors' experiments (pixel x, y), from tests/data/SOURCES.md.
TASKS = {
    "THPP/MESS.png": [(708, 281), (368, 535), (116, 82), (129, 1161), (933, 1193)],
    "THPP/TRAP.png": [(660, 958), (435, 327), (306, 1177), (203, 58), (1168, 316)],
    "THPP/GAME.png": [(1236, 1346), (365, 1990), (443, 670), (1809, 655), (2108, 1562)],
    "THPP/MAZE.png": [(1540, 1080), (932, 631), (641, 1915), (1538, 190), (2186, 942)],
    "kSNPP/MESS.png": [(1000, 1125), (200, 150)],
    "kSNPP/MAZE.png": [(1100, 2200), (2360, 360)],
    "kSNPP/GAME.png": [(180, 320), (2400, 2350)],
    "kSNPP/FLOOR.png": [(800, 1900), (1300, 170)],
}


def ids(paths):
    return [str(p.relative_to(DATA)) for p in paths]


def sane(mask: np.ndarray, shape: tuple[int, int]) -> None:
    assert mask.dtype == bool and mask.shape == shape
    assert 0 < mask.mean() < 1


@pytest.mark.parametrize("path", YAMLS, ids=ids(YAMLS))
def test_ros_yaml(path):
    cfg = yaml.safe_load(path.read_text())
    image = Path(cfg["image"])
    image = image if image.is_absolute() else path.parent / image
    if not image.is_file():  # e.g. an absolute path on the author's machine, or Git LFS only
        with pytest.raises(CdtError) as e:
            read_source(path)
        assert str(image) in str(e.value) and "\n" not in str(e.value)
        return
    src = read_source(path)
    h, w = cv2.imread(str(image), cv2.IMREAD_UNCHANGED).shape[:2]
    sane(src.occupied, (h, w))
    assert src.kind == "ros" and src.frame.name == "world"
    assert src.params["free_thresh"] == cfg["free_thresh"]
    res, (ox, oy) = cfg["resolution"], cfg["origin"][:2]
    np.testing.assert_allclose(src.frame.to_frame(np.array([0.0, h])), [ox, oy], atol=1e-9)
    pts = np.random.default_rng(0).uniform([0, 0], [w, h], size=(100, 2))
    world = src.frame.to_frame(pts)
    assert (world[:, 0] >= ox - 1e-9).all() and (world[:, 1] >= oy - 1e-9).all()
    np.testing.assert_allclose(src.frame.to_pixel(world), pts, atol=1e-9)
    assert src.frame.length_to_pixels(res) == pytest.approx(1.0)
    np.testing.assert_array_equal(read_source(path, frame="pixel").occupied, src.occupied)


@pytest.mark.parametrize("path", GRIDS, ids=ids(GRIDS))
def test_movingai(path):
    header = dict(line.split()[:2] for line in path.read_text().splitlines()[:3])
    src = read_source(path)
    sane(src.occupied, (int(header["height"]), int(header["width"])))
    assert src.frame.name == "pixel"
    png = path.with_suffix(".png")  # rendered beside some grids: free white, blocked black
    if png.is_file():
        np.testing.assert_array_equal(read_source(png).occupied, src.occupied)


@pytest.mark.parametrize("path", AUTHORS, ids=ids(AUTHORS))
def test_authors_png(path):
    src = read_source(path)
    sane(src.occupied, cv2.imread(str(path), cv2.IMREAD_UNCHANGED).shape[:2])
    for x, y in TASKS.get(str(path.relative_to(DATA / "authors")), []):
        assert not src.occupied[y, x], f"task point {(x, y)} is blocked"
