"""Random and mutated bytes into every reader: only CdtError (or a successful read) comes out."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdt_cli.api import build_map, load_init, load_map
from cdt_cli.errors import CdtError
from cdt_cli.io.readers import read_source

REPO = Path(__file__).resolve().parents[1]
SUFFIXES = [".png", ".pgm", ".yaml", ".map", ".geojson", ".bmp", ".tif", ""]
FUZZ = settings(
    max_examples=500,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


def _valid_sources(folder: Path) -> dict[str, bytes]:
    """Small valid files of every kind, to mutate."""
    img = np.full((16, 16), 255, np.uint8)
    img[5:9, 5:9] = 0
    out = {ext: cv2.imencode(ext, img)[1].tobytes() for ext in (".png", ".pgm", ".bmp", ".tif")}
    (folder / "img.pgm").write_bytes(out[".pgm"])
    out[".yaml"] = (
        b"image: img.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        b"occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    out[".map"] = b"type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"
    ring = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]
    hole = [[3, 3], [6, 3], [6, 6], [3, 6], [3, 3]]
    out[".geojson"] = json.dumps(
        {
            "type": "FeatureCollection",
            "features": [
                {
                    "type": "Feature",
                    "properties": {"role": "boundary"},
                    "geometry": {"type": "Polygon", "coordinates": [ring, hole]},
                }
            ],
        }
    ).encode()
    return out


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    sources = _valid_sources(d)
    m = build_map(REPO / "maps" / "trap.png")
    m.save(d / "ok.cdtmap")
    t = m.topology
    start = t.corners[t.cell_corners[t.cell_ptr[0] : t.cell_ptr[1]]].mean(axis=0)
    m.set_init(start).save(d / "ok.cdtinit")
    return d, sources


def _read(path: Path, reader) -> None:
    try:
        reader(path)
    except CdtError as e:
        assert str(e) and "\n" not in str(e)


def _mutate(data: bytes, edits: list[tuple[int, int]], cut: int | None) -> bytes:
    b = bytearray(data)
    for pos, value in edits:
        b[pos % len(b)] = value
    return bytes(b[: cut % (len(b) + 1)] if cut is not None else b)


EDITS = st.lists(st.tuples(st.integers(0, 1 << 20), st.integers(0, 255)), max_size=6)


@FUZZ
@given(data=st.binary(max_size=600), suffix=st.sampled_from(SUFFIXES))
def test_random_bytes_into_read_source(workdir, data, suffix):
    d, _ = workdir
    f = d / f"random{suffix}"
    f.write_bytes(data)
    _read(f, read_source)


@FUZZ
@given(
    kind=st.sampled_from([".png", ".pgm", ".bmp", ".tif", ".yaml", ".map", ".geojson"]),
    edits=EDITS,
    cut=st.none() | st.integers(0, 1 << 20),
)
def test_mutated_map_sources_into_read_source(workdir, kind, edits, cut):
    d, sources = workdir
    f = d / f"mutated{kind}"
    f.write_bytes(_mutate(sources[kind], edits, cut))
    _read(f, read_source)


@FUZZ
@given(data=st.binary(max_size=400))
def test_random_bytes_into_load_map_and_load_init(workdir, data):
    d, _ = workdir
    for suffix, reader in ((".cdtmap", load_map), (".cdtinit", load_init)):
        f = d / f"random{suffix}"
        f.write_bytes(data)
        _read(f, reader)


@FUZZ
@given(
    which=st.sampled_from(["ok.cdtmap", "ok.cdtinit"]),
    edits=EDITS.filter(bool),
    cut=st.none() | st.integers(0, 1 << 20),
)
def test_mutated_cdt_files_are_refused_or_identical(workdir, which, edits, cut):
    d, _ = workdir
    original = (d / which).read_bytes()
    mutated = _mutate(original, edits, cut)
    f = d / f"mutated-{which}"
    f.write_bytes(mutated)
    reader = (
        load_map
        if which.endswith(".cdtmap")
        else (lambda p: load_init(p, map_path=d / "ok.cdtmap"))
    )
    if mutated == original:
        reader(f)  # a no-op mutation must still load
        return
    with pytest.raises(CdtError):  # the checksum catches every change
        reader(f)
