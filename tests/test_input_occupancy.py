"""Occupancy classification against a per-pixel transcription of nav2 map_server's loop."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from cdt_cli.errors import CdtError
from cdt_cli.geometry.occupancy import classify, shade_of


def nav2_cell(pixel, maxval, occupied_thresh, free_thresh, negate, mode):
    """One OccupancyGrid value as nav2 computes it (grey is three equal channels, alpha last)."""
    pixel = [int(v) for v in np.atleast_1d(pixel)]
    has_alpha = len(pixel) in (2, 4)
    colour = pixel[:-1] if has_alpha else pixel
    if len(colour) == 1:
        colour = colour * 3
    channels = list(colour)
    if mode == "trinary" and has_alpha:
        channels.append(pixel[-1])
    shade = sum(channels) / len(channels) / maxval
    occ = shade if negate else 1.0 - shade
    if mode == "trinary":
        return 100 if occupied_thresh < occ else (0 if occ < free_thresh else -1)
    if mode == "scale":
        if has_alpha and pixel[-1] != maxval:
            return -1
        if occupied_thresh < occ:
            return 100
        if occ < free_thresh:
            return 0
        return round((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
    value = round(shade * 255)
    return value if 0 <= value <= 100 else -1


def reference_blocked(image, unknown, **opts):
    maxval = 255 if image.dtype == np.uint8 else 65535
    h, w = image.shape[:2]
    out = np.zeros((h, w), bool)
    for i in range(h):
        for j in range(w):
            cell = nav2_cell(image[i, j], maxval, **opts)
            out[i, j] = cell != 0 and not (cell == -1 and unknown == "free")
    return out


images = st.sampled_from([np.uint8, np.uint16]).flatmap(
    lambda dt: st.sampled_from([(), (2,), (3,), (4,)]).flatmap(
        lambda ch: hnp.arrays(
            dt,
            st.tuples(st.integers(1, 6), st.integers(1, 6)).map(lambda s: s + ch),
            elements=st.one_of(
                st.integers(0, np.iinfo(dt).max),
                st.sampled_from([0, np.iinfo(dt).max]),
            ),
        )
    )
)
thresholds = st.tuples(st.floats(0, 1), st.floats(0, 1)).filter(lambda t: t[0] < t[1])


@settings(max_examples=300, deadline=None)
@given(
    images,
    thresholds,
    st.booleans(),
    st.sampled_from(["trinary", "scale", "raw"]),
    st.sampled_from(["obstacle", "free"]),
)
def test_matches_nav2(image, th, negate, mode, unknown):
    opts = dict(free_thresh=th[0], occupied_thresh=th[1], negate=negate, mode=mode)
    got = classify(image, unknown=unknown, **opts)
    assert got.dtype == bool and got.shape == image.shape[:2]
    np.testing.assert_array_equal(got, reference_blocked(image, unknown, **opts))


def test_map_saver_levels():
    """map_saver writes 254 free, 0 occupied, 205 unknown (with its 0.196 free threshold)."""
    img = np.array([[254, 0, 205]], np.uint8)
    assert classify(img, free_thresh=0.196).tolist() == [[False, True, True]]
    assert classify(img, free_thresh=0.196, unknown="free").tolist() == [[False, True, False]]
    assert classify(img, free_thresh=0.196, negate=True).tolist() == [[True, False, True]]


def test_transparency():
    white = [255, 255, 255]
    img = np.array([[white + [255], white + [0]]], np.uint8)
    # Trinary: alpha averages in, a transparent white pixel lands between the thresholds.
    assert classify(img).tolist() == [[False, True]]
    assert classify(img, unknown="free").tolist() == [[False, False]]
    # Scale: any transparency is unknown; raw ignores alpha.
    assert classify(img, mode="scale", unknown="free").tolist() == [[False, False]]
    assert classify(img, mode="scale").tolist() == [[False, True]]
    assert classify(img, mode="raw").tolist() == [[True, True]]


def test_shade_of():
    rgba = np.array([[[0, 0, 0, 255], [255, 255, 255, 0], [30, 60, 90, 51]]], np.uint8)
    shade, alpha = shade_of(rgba)
    np.testing.assert_allclose(shade, [[0.0, 1.0, 60 / 255]], rtol=1e-6)
    np.testing.assert_allclose(alpha, [[1.0, 0.0, 0.2]], rtol=1e-6)
    grey16 = np.array([[0, 65535, 32768]], np.uint16)
    shade, alpha = shade_of(grey16)
    assert alpha is None
    np.testing.assert_allclose(shade, [[0.0, 1.0, 32768 / 65535]], rtol=1e-6)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(occupied_thresh=1.5),
        dict(free_thresh=-0.1),
        dict(free_thresh=0.7, occupied_thresh=0.65),
        dict(free_thresh=0.5, occupied_thresh=0.5),
        dict(free_thresh=float("nan")),
        dict(occupied_thresh="0.6"),
        dict(mode="binary"),
        dict(unknown="maybe"),
    ],
)
def test_bad_options(kwargs):
    with pytest.raises(CdtError):
        classify(np.zeros((2, 2), np.uint8), **kwargs)


@pytest.mark.parametrize(
    "image",
    [np.zeros((2, 2), np.float32), np.zeros((2, 2, 5), np.uint8), np.zeros((0, 3), np.uint8)],
)
def test_bad_arrays(image):
    with pytest.raises(CdtError):
        classify(image)


@pytest.mark.parametrize("channels", [(), (3,)])
def test_huge_image_makes_no_copy(channels):
    """A 9706 x 9706 map (the Deutsches Museum size) is classified in one pass: the only
    allocation is the mask itself (one byte a pixel), no float or channel copy of the image
    (how long it takes is measured in bench/, not here)."""
    n = 9706
    row = np.where(np.arange(n) % 7 == 0, 0, 254).astype(np.uint8)
    img = np.ascontiguousarray(
        np.broadcast_to(row.reshape((1, n) + (1,) * len(channels)), (n, n) + channels)
    )
    tracemalloc.start()
    try:
        blocked = classify(img)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert blocked[0].tolist() == (row == 0).tolist()
    assert blocked.all(axis=0).tolist() == (row == 0).tolist()
    assert peak < 1.1 * n * n, f"{peak / (n * n):.2f} bytes a pixel"
