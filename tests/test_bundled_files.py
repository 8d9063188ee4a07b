"""Every bundled map: the .cdtmap round-trips exactly and info / export / render work on it."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import run_cli

import cdt_cli

MAPS = Path(__file__).resolve().parents[1] / "maps"
BUNDLED = sorted(
    p
    for p in MAPS.rglob("*")
    if p.suffix in (".png", ".yaml")
    and not (p.suffix == ".png" and p.with_suffix(".yaml").exists())
)


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: str(p.relative_to(MAPS)))
def test_round_trip_and_tools(path, tmp_path):
    m = cdt_cli.build_map(path)
    out = tmp_path / "m.cdtmap"
    m.save(out)
    back = cdt_cli.load_map(out)
    for name, a in m.topology.arrays().items():
        b = back.topology.arrays()[name]
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    assert back.frame == m.frame and back.map_id == m.map_id
    stored, built = back.locator.arrays(), m.locator.arrays()
    assert stored.keys() == built.keys()
    assert all(np.array_equal(stored[k], built[k]) for k in stored)
    init = m.set_init(m.snap(tuple(back.topology.corners[0])))
    init.save(tmp_path / "m.cdtinit")
    again = cdt_cli.load_init(tmp_path / "m.cdtinit")
    for name, a in init.arrays.items():
        assert np.array_equal(a, again.arrays[name]), name
    code, out_text, _ = run_cli("info", out, "--json")
    assert code == 0 and json.loads(out_text)["cells"] == m.topology.n_cells
    code, _, _ = run_cli("export", out, "-o", tmp_path / "m.geojson")
    features = json.loads((tmp_path / "m.geojson").read_text())["features"]
    roles = [f["properties"]["role"] for f in features]
    assert code == 0 and roles.count("cell") == m.topology.n_cells
    assert roles.count("cutline") == m.topology.n_cutlines
    code, _, _ = run_cli("render", out, "-o", tmp_path / "m.png", "--max-size", "800")
    img = cv2.imread(str(tmp_path / "m.png"))
    assert code == 0 and img is not None and max(img.shape[:2]) >= 600


@pytest.mark.parametrize(
    "key,value", [("loc_bucket_cells", 10**6), ("loc_size", 0), ("loc_bucket_ptr", -1)]
)
def test_hostile_point_location_is_refused(tmp_path, key, value):
    from cdt_cli.errors import FileFormatError
    from cdt_cli.io.cdtmap import VERSION
    from cdt_cli.io.container import Document, read_document, write_document

    m = cdt_cli.build_map(MAPS / "maze.png")
    m.save(tmp_path / "m.cdtmap")
    doc = read_document(tmp_path / "m.cdtmap", format="cdtmap", max_version=VERSION)
    arrays = {k: np.array(v) for k, v in doc.arrays.items()}
    arrays[key][-1] = value
    write_document(tmp_path / "bad.cdtmap", Document(doc.header, arrays, doc.meta))
    with pytest.raises(FileFormatError, match="point location"):
        cdt_cli.load_map(tmp_path / "bad.cdtmap")
