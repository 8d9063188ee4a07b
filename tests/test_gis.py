"""GIS: fields georeferenced from the frame's scale, CRS-aware GeoJSON maps (lon/lat planned in
metres, a ``crs`` member, ``--crs``), GeoTIFF tags read back with tifffile, north-up pictures."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import tifffile
from cli_run import run_cli

import cdt_cli

UTM_ORIGIN = (500016.3683739329, 5000024.995574993)


@pytest.fixture(scope="module")
def utm_ros(tmp_path_factory):
    """The ROS map of issue 19, item 3: at UTM, resolution 0.1."""
    d = tmp_path_factory.mktemp("utm")
    img = np.full((60, 80), 254, np.uint8)
    img[10:50, 40] = 0
    img[20:25, 60:70] = 0
    cv2.imwrite(str(d / "u.pgm"), img)
    (d / "u.yaml").write_text(
        f"image: u.pgm\nresolution: 0.1\norigin: [{UTM_ORIGIN[0]!r}, {UTM_ORIGIN[1]!r}, 0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    m = cdt_cli.build_map(d / "u.yaml")
    m.save(d / "u.cdtmap")
    init = m.set_init((UTM_ORIGIN[0] + 1.05, UTM_ORIGIN[1] + 1.05))
    init.save(d / "u.cdtinit")
    return d, init


def _centres_equal_get_goal(init, field, origin, step, rows, cols) -> None:
    """``field[r, c]`` is ``get_goal`` at origin + (c + 0.5, r + 0.5) * step, bit for bit."""
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        x, y = origin[0] + (c + 0.5) * step[0], origin[1] + (r + 0.5) * step[1]
        res = init.get_goal((x, y))
        want = res.length if res.reachable else np.inf
        assert field[r, c] == want, (r, c)


def test_utm_ros_field_step_is_the_frame_scale(utm_ros, tmp_path):
    d, init = utm_ros
    g = init.field_grid()
    assert g["step"] == [0.1, -0.1]
    assert g["origin"] == [UTM_ORIGIN[0], UTM_ORIGIN[1] + 60 * 0.1]
    assert init.field_grid(scale=2)["step"] == [0.1 * 0.5, -0.1 * 0.5]
    field = init.distance_field(dtype=np.float64)
    rows, cols = np.indices(field.shape)[:, ::4, ::4].reshape(2, -1)
    _centres_equal_get_goal(init, field, g["origin"], g["step"], rows, cols)
    assert run_cli("distance-field", d / "u.cdtinit", "-o", tmp_path / "f.npy")[0] == 0
    assert run_cli("distance-field", d / "u.cdtinit", "-o", tmp_path / "f.tif")[0] == 0
    side = json.loads((tmp_path / "f.npy.json").read_text())
    assert side["step"] == [0.1, -0.1] and side["origin"] == g["origin"]
    with tifffile.TiffFile(tmp_path / "f.tif") as tif:
        tags = {t.code: t.value for t in tif.pages[0].tags.values()}
    assert tags[33550][:2] == (0.1, 0.1)
    assert tags[33922][3:5] == tuple(g["origin"])
