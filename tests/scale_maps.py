"""Maps that grow: speckled rasters, star obstacles and fields of small squares.

Shared by the scale tests (tests/test_scale.py) and bench/bench_scale.py, so that the figures
and the tests are about the same inputs.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np


def speckle(n: int, density: float = 0.3, seed: int = 0) -> np.ndarray:
    """A SLAM-like noisy scan: every pixel blocked with probability ``density``."""
    return np.random.default_rng(seed).random((n, n)) < density


def save_png(blocked: np.ndarray, path: Path) -> Path:
    """Blocked pixels black, free white (read back with the default thresholds)."""
    import cv2

    cv2.imwrite(str(path), np.where(blocked, 0, 255).astype(np.uint8))
    return path


def star_ring(vertices: int, centre: float = 500.0, r_out: float = 400.0, r_in: float = 200.0):
    """``vertices`` points of a star with alternating radii (every other vertex reflex)."""
    t = np.arange(vertices) * (2 * math.pi / vertices)
    r = np.where(np.arange(vertices) % 2 == 0, r_out, r_in)
    xy = np.column_stack([centre + r * np.cos(t), centre + r * np.sin(t)])
    return np.vstack([xy, xy[:1]]).tolist()


def _feature(role: str, ring: list) -> dict:
    return {
        "type": "Feature",
        "properties": {"role": role},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }


def _square(x0: float, y0: float, x1: float, y1: float) -> list:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]


def star_geojson(vertices: int, r_in: float = 200.0) -> dict:
    """One star obstacle of ``vertices`` vertices (tips at radius 400, notches at ``r_in``)
    inside a 1000 x 1000 square domain."""
    return {
        "type": "FeatureCollection",
        "features": [
            _feature("boundary", _square(0, 0, 1000, 1000)),
            _feature("obstacle", star_ring(vertices, r_in=r_in)),
        ],
    }


def circle_geojson(vertices: int, radius: float = 300.0) -> dict:
    """A round pond as CAD and GIS buffers export it: a regular ``vertices``-gon of
    ``radius`` centred in a 1000 x 1000 square domain (every vertex reflex in free space)."""
    t = np.arange(vertices) * (2 * math.pi / vertices)
    xy = np.column_stack([500 + radius * np.cos(t), 500 + radius * np.sin(t)])
    ring = np.vstack([xy, xy[:1]]).tolist()
    return {
        "type": "FeatureCollection",
        "features": [_feature("boundary", _square(0, 0, 1000, 1000)), _feature("obstacle", ring)],
    }


def squares_geojson(count: int, seed: int = 0) -> dict:
    """``count`` small disjoint squares on a jittered grid inside a square domain."""
    side = math.ceil(math.sqrt(count))
    rng = np.random.default_rng(seed)
    jitter = rng.random((count, 2)) * 4
    obstacles = []
    for k in range(count):
        x, y = 10 * (k % side) + 3 + jitter[k, 0], 10 * (k // side) + 3 + jitter[k, 1]
        obstacles.append(_feature("obstacle", _square(x, y, x + 2, y + 2)))
    return {
        "type": "FeatureCollection",
        "features": [_feature("boundary", _square(0, 0, 10 * side + 6, 10 * side + 6))] + obstacles,
    }


def write_json(doc: dict, path: Path) -> Path:
    path.write_text(json.dumps(doc))
    return path
