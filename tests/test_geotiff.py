"""distance-field georeferencing: a world-frame map's TIFF carries GeoTIFF tags (pixel scale,
tie point, key directory) that place every pixel where the .npy sidecar says, values equal to
the .npy; a pixel-frame map's TIFF carries none."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import tifffile
from cli_run import run_cli

import cdt_cli

RES, OX, OY = 0.05, -3.5, 12.25


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    d = tmp_path_factory.mktemp("geo")
    img = np.full((24, 36), 254, np.uint8)
    img[4:20, 17] = 0
    img[8:12, 25:29] = 0
    cv2.imwrite(str(d / "m.pgm"), img)
    (d / "m.yaml").write_text(
        f"image: m.pgm\nresolution: {RES}\norigin: [{OX}, {OY}, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    m = cdt_cli.build_map(d / "m.yaml")
    m.save(d / "m.cdtmap")
    init = m.set_init((OX + 0.3, OY + 0.2))
    init.save(d / "s.cdtinit")
    return d, init


@pytest.mark.parametrize("scale", ["1", "2"])
def test_geotiff_tags_and_values_match_the_npy(world, scale):
    d, init = world
    for name in ("f.tif", "f.npy"):
        code, _, err = run_cli("distance-field", d / "s.cdtinit", "-o", d / name, "--scale", scale)
        assert code == 0, err
    npy = np.load(d / "f.npy")
    side = json.loads((d / "f.npy.json").read_text())
    with tifffile.TiffFile(d / "f.tif") as tif:
        page = tif.pages[0]
        values = page.asarray()
        tags = {t.code: t.value for t in page.tags.values()}
    assert values.dtype == np.float32 and np.array_equal(values, npy, equal_nan=True)
    step = RES / float(scale)
    assert tags[33550] == pytest.approx((step, step, 0.0))
    # the tie point is the outer corner of pixel (0, 0): the image's top-left, y up
    assert tags[33922] == pytest.approx((0, 0, 0, OX, OY + 24 * RES, 0))
    keys = tags[34735]
    assert keys[:4] == (1, 1, 0, 4) and len(keys) == 4 * 5
    assert side["origin"] == pytest.approx([OX, OY + 24 * RES])
    assert side["step"] == pytest.approx([step, -step])
    assert side["shape"] == list(npy.shape) and side["frame"]["name"] == "world"
    # a pixel's value is the distance at the centre the tags give it
    rows, cols = np.nonzero(np.isfinite(values))
    pick = np.random.default_rng(0).choice(len(rows), 30, replace=False)
    r, c = rows[pick], cols[pick]
    sx, sy = tags[33550][:2]
    tx, ty = tags[33922][3:5]
    centres = np.column_stack([tx + (c + 0.5) * sx, ty - (r + 0.5) * sy])
    want = init.distances(centres).astype(np.float32)
    assert np.allclose(values[r, c], want, rtol=1e-6)


def test_pixel_frame_tiff_has_no_georeferencing(tmp_path):
    img = np.full((20, 30), 255, np.uint8)
    img[5:15, 14] = 0
    cv2.imwrite(str(tmp_path / "p.png"), img)
    m = cdt_cli.build_map(tmp_path / "p.png")
    m.save(tmp_path / "p.cdtmap")
    m.set_init((3.0, 3.0)).save(tmp_path / "p.cdtinit")
    code, _, err = run_cli("distance-field", tmp_path / "p.cdtinit", "-o", tmp_path / "p.tif")
    assert code == 0, err
    with tifffile.TiffFile(tmp_path / "p.tif") as tif:
        codes = {t.code for t in tif.pages[0].tags.values()}
    assert not codes & {33550, 33922, 34735}
