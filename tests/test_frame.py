"""Frames: the affine pixel -> map conversion every command's coordinates go through."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame

finite = st.floats(-1e6, 1e6, allow_nan=False)
resolution = st.floats(1e-4, 1e3, allow_nan=False)


@given(
    finite,
    finite,
    resolution,
    st.integers(1, 20000),
    st.lists(st.tuples(finite, finite), min_size=1, max_size=20),
)
def test_round_trip_and_affine(ox, oy, res, height, points):
    fr = Frame.ros_world(ox, oy, res, height)
    px = np.array(points)
    xy = fr.to_frame(px)
    assert xy.shape == px.shape
    # Round-off of the affine map: a few ulps of the largest world coordinate, in pixels.
    ulps = 8 * np.finfo(float).eps * (abs(ox) + abs(oy) + res * (1e6 + height)) / res
    np.testing.assert_allclose(fr.to_pixel(xy), px, rtol=0, atol=ulps)
    np.testing.assert_allclose(xy[:, 0], ox + res * px[:, 0], rtol=1e-15, atol=0)


def test_ros_world_matches_map_server_convention():
    """Bottom-left image corner at the YAML origin, y up, one pixel = one resolution."""
    fr = Frame.ros_world(-10.0, -5.0, 0.05, 200)
    corners_px = np.array([[0.0, 200.0], [0.0, 0.0], [100.0, 200.0]])
    np.testing.assert_allclose(
        fr.to_frame(corners_px), [[-10.0, -5.0], [-10.0, 5.0], [-5.0, -5.0]], atol=1e-12
    )
    assert fr.name == "world"
    assert fr.length_to_pixels(0.45) == pytest.approx(9.0)


def test_distances_scale_uniformly():
    fr = Frame.ros_world(3.0, 4.0, 0.1, 50)
    a, b = np.array([1.0, 2.0]), np.array([7.0, 10.0])
    d_px = np.linalg.norm(a - b)
    d_world = np.linalg.norm(fr.to_frame(a) - fr.to_frame(b))
    assert d_world == pytest.approx(0.1 * d_px)
    assert fr.length_to_pixels(d_world) == pytest.approx(d_px)


def test_identity():
    fr = Frame.identity()
    pts = np.random.default_rng(1).normal(size=(5, 2))
    np.testing.assert_array_equal(fr.to_frame(pts), pts)
    np.testing.assert_array_equal(fr.to_pixel(pts), pts)
    assert fr.length_to_pixels(2.5) == 2.5


def test_dict_round_trip():
    fr = Frame.ros_world(-1.5, 2.25, 0.025, 1000)
    d = fr.to_dict()
    assert d["name"] == "world"
    back = Frame.from_dict(d)
    assert back == fr
    assert all(isinstance(v, float) for v in back.origin + back.scale)


@pytest.mark.parametrize(
    "d",
    [
        {"name": "world", "origin": [0, 0]},
        {"name": "moon", "origin": [0, 0], "scale": [1, 1]},
        {"name": 3, "origin": [0, 0], "scale": [1, 1]},
        {"name": "world", "origin": [0, math.nan], "scale": [1, -1]},
        {"name": "world", "origin": [0, math.inf], "scale": [1, -1]},
        {"name": "world", "origin": [0, "1"], "scale": [1, -1]},
        {"name": "world", "origin": [True, 0], "scale": [1, -1]},
        {"name": "world", "origin": [0, 0, 0], "scale": [1, -1]},
        {"name": "world", "origin": "00", "scale": [1, -1]},
        {"name": "world", "origin": [0, 0], "scale": [0, 0]},
        {"name": "world", "origin": [0, 0], "scale": [1, -2]},
        ["world", [0, 0], [1, 1]],
    ],
)
def test_from_dict_rejects_malformed(d):
    with pytest.raises(CdtError):
        Frame.from_dict(d)
