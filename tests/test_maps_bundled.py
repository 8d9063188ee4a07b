"""The bundled maps: they load, have the documented sizes, tasks are free, all are credited."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

MAPS = Path(__file__).resolve().parents[1] / "maps"
TASKS = json.loads((MAPS / "tasks.json").read_text())
IMAGE_SUFFIXES = {".png", ".pgm", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".map"}


def _load(name: str) -> np.ndarray:
    img = cv2.imread(str(MAPS / TASKS[name]["image"]), cv2.IMREAD_GRAYSCALE)
    assert img is not None, f"{name} does not load"
    return img


def _independent_obstacles(img: np.ndarray) -> int:
    n, labels = cv2.connectedComponents((img < 128).astype(np.uint8), connectivity=8)
    border = np.unique(np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]])
    return n - 1 - int(np.count_nonzero(border))


def test_the_four_paper_maps_are_listed():
    assert set(TASKS) == {"cluttered", "trap", "maze", "museum"}
    assert TASKS["museum"]["size"] == [9706, 9706]
    assert all(TASKS[n]["size"] == [1000, 1000] for n in ("cluttered", "trap", "maze"))


@pytest.mark.parametrize("name", sorted(TASKS))
def test_map_matches_its_documentation(name):
    img = _load(name)
    task = TASKS[name]
    assert [img.shape[1], img.shape[0]] == task["size"]
    assert set(np.unique(img)) <= {0, 255}
    assert _independent_obstacles(img) == task["independent_obstacles"]


@pytest.mark.parametrize("name", sorted(TASKS))
def test_tasks_are_free_and_connected(name):
    img = _load(name)
    free = (img == 255).astype(np.uint8)
    _, labels = cv2.connectedComponents(free, connectivity=4)
    points = [TASKS[name]["start"], *TASKS[name]["goals"]]
    assert len(points) == 5
    comps = set()
    for x, y in points:
        # a lattice point is free when the four pixels around it are
        around = img[y - 1 : y + 1, x - 1 : x + 1]
        assert around.shape == (2, 2) and (around == 255).all(), (name, x, y)
        comps.add(int(labels[y, x]))
    assert len(comps) == 1, f"{name}: start and goals are in different components"


def test_museum_png_stays_small():
    assert (MAPS / "museum.png").stat().st_size < 1_000_000


def test_bundle_stays_a_few_megabytes():
    total = sum(p.stat().st_size for p in MAPS.rglob("*") if p.is_file())
    assert total < 5_000_000


def test_every_map_file_is_credited():
    sources = (MAPS / "SOURCES.md").read_text()
    files = [p for p in MAPS.rglob("*") if p.suffix.lower() in IMAGE_SUFFIXES | {".yaml"}]
    assert files
    for p in files:
        assert f"`{p.relative_to(MAPS).as_posix()}`" in sources, f"{p} is not in SOURCES.md"


@pytest.mark.parametrize("path", sorted(MAPS.rglob("*.yaml")), ids=lambda p: p.name)
def test_yaml_images_resolve_relative_to_the_yaml(path):
    doc = yaml.safe_load(path.read_text())
    image = Path(doc["image"])
    assert not image.is_absolute()
    img = cv2.imread(str(path.parent / image), cv2.IMREAD_UNCHANGED)
    assert img is not None and img.ndim == 2


def test_generator_reproduces_the_small_maps(tmp_path):
    """The script is deterministic: it rebuilds the bundled images and tasks byte for byte."""
    script = MAPS / "make_paper_maps.py"
    subprocess.run([sys.executable, str(script), str(tmp_path)], check=True, capture_output=True)
    for name in ("cluttered.png", "trap.png", "maze.png", "tasks.json"):
        assert (tmp_path / name).read_bytes() == (MAPS / name).read_bytes(), name
    museum = cv2.imread(str(tmp_path / "museum.png"), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(museum, _load("museum"))
