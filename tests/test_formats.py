"""The cdt file container and .cdtmap: round trips, every kind of damage, atomic writes."""

from __future__ import annotations

import hashlib
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdt_cli.errors import CdtError, FileFormatError
from cdt_cli.io import cdtmap, container
from cdt_cli.io.cdtmap import load_map, save_map, validate_topology
from cdt_cli.io.container import Document, encode_document, read_document, write_document
from cdt_cli.mesh.topology import Topology

REPO = Path(__file__).resolve().parents[1]
FAST = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


# ---------------------------------------------------------------- hand-built topologies


def topology_from_cells(
    corners: list[tuple[float, float]],
    rings: list[list[int]],
    ring_is_hole: list[bool],
    cells: list[list[int]],
) -> Topology:
    """A one-component Topology whose cutlines are the cell edges that two cells share."""
    edges = [(i, a, b) for i, c in enumerate(cells) for a, b in zip(c, c[1:] + c[:1], strict=True)]
    owners: dict[tuple[int, int], list[int]] = {}
    for i, a, b in edges:
        owners.setdefault((min(a, b), max(a, b)), []).append(i)
    shared = [key for key, cs in owners.items() if len(cs) == 2]
    ids = {key: e for e, key in enumerate(shared)}
    xy = np.asarray(corners, np.float64)
    reflex = np.zeros(len(xy), bool)  # in these samples exactly the corners of square holes
    for ring, hole in zip(rings, ring_is_hole, strict=True):
        reflex[ring] = hole
    return Topology(
        corners=xy,
        corner_reflex=reflex,
        ring_ptr=np.cumsum([0] + [len(r) for r in rings]),
        ring_corners=np.concatenate(rings),
        ring_component=np.zeros(len(rings), np.int32),
        ring_is_hole=np.asarray(ring_is_hole, bool),
        cell_ptr=np.cumsum([0] + [len(c) for c in cells]),
        cell_corners=np.concatenate(cells),
        cell_edge_cutline=np.array([ids.get((min(a, b), max(a, b)), -1) for _, a, b in edges]),
        cutlines=np.array(shared, np.int32).reshape(-1, 2),
        cutline_cells=np.array([owners[key] for key in shared], np.int32).reshape(-1, 2),
        cell_component=np.zeros(len(cells), np.int32),
        component_holes=np.array([sum(ring_is_hole)]),
        bounds=np.r_[xy.min(axis=0), xy.max(axis=0)],
    )


def two_triangles() -> Topology:
    """The unit square split into two triangles by its diagonal."""
    return topology_from_cells(
        [(0, 0), (1, 0), (1, 1), (0, 1)], [[0, 1, 2, 3]], [False], [[0, 1, 2], [0, 2, 3]]
    )


def square_with_hole() -> Topology:
    """A 10 x 10 square around a 2 x 2 hole, cut into four trapezoids."""
    return topology_from_cells(
        [(0, 0), (10, 0), (10, 10), (0, 10), (4, 4), (4, 6), (6, 6), (6, 4)],
        [[0, 1, 2, 3], [4, 5, 6, 7]],
        [False, True],
        [[0, 1, 7, 4], [1, 2, 6, 7], [2, 3, 5, 6], [3, 0, 4, 5]],
    )


def fan(k: int) -> Topology:
    """A regular k-gon triangulated from its first vertex: k - 2 cells, k - 3 cutlines."""
    angles = np.linspace(0, 2 * np.pi, k, endpoint=False)
    corners = [(100 * np.cos(a), 100 * np.sin(a)) for a in angles]
    cells = [[0, i, i + 1] for i in range(1, k - 1)]
    return topology_from_cells(corners, [list(range(k))], [False], cells)


def assert_same_topology(a: Topology, b: Topology) -> None:
    for name, arr in a.arrays().items():
        other = b.arrays()[name]
        assert arr.dtype == other.dtype and arr.shape == other.shape, name
        assert arr.tobytes() == other.tobytes(), name


def forge(header: dict, payload: object) -> bytes:
    """File bytes with a valid checksum around any header and payload: a hostile but intact file."""
    body = msgpack.packb(payload, use_bin_type=True)
    head = bytearray(msgpack.packb({**header, "payload_bytes": len(body), "sha256": bytes(32)}))
    digest = hashlib.sha256(head)
    digest.update(body)
    head[-32:] = digest.digest()
    return bytes(head) + body


def read_bytes(data: bytes, tmp_path: Path, **kwargs) -> Document:
    path = tmp_path / "doc.bin"
    path.write_bytes(data)
    return read_document(path, **{"format": "t", "max_version": 1, **kwargs})


# ---------------------------------------------------------------- round trips

DTYPES = ["<f8", "<f4", "<i8", "<i4", "<i2", "|i1", "|u1", "<u4", "|b1", "<c16"]
json_scalars = st.none() | st.booleans() | st.integers(-(2**63), 2**63 - 1) | st.text(max_size=20)
json_like = st.recursive(
    json_scalars | st.floats(allow_nan=False),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=20,
)


@st.composite
def arrays(draw) -> np.ndarray:
    dtype = np.dtype(draw(st.sampled_from(DTYPES)))
    shape = tuple(draw(st.lists(st.integers(0, 5), max_size=3)))
    raw = draw(
        st.binary(
            min_size=dtype.itemsize * int(np.prod(shape)),
            max_size=dtype.itemsize * int(np.prod(shape)),
        )
    )
    a = (
        np.frombuffer(raw, np.uint8).view(dtype)
        if dtype.kind != "b"
        else np.frombuffer(raw, np.uint8) % 2 == 1
    )
    return a.reshape(shape)


@FAST
@given(
    named=st.dictionaries(st.text(min_size=1, max_size=10), arrays(), max_size=5),
    meta=st.dictionaries(st.text(max_size=8), json_like, max_size=5),
    params=st.dictionaries(st.text(max_size=8), json_like, max_size=3),
)
def test_document_round_trip_is_identical(tmp_path: Path, named, meta, params) -> None:
    header = {"format": "t", "version": 1, "created_by": "test", "source_sha256": "0" * 64}
    doc = Document(header={**header, "params": params}, arrays=named, meta=meta)
    path = tmp_path / "doc.bin"
    write_document(path, doc)
    back = read_document(path, format="t", max_version=1)
    assert back.header == doc.header
    assert back.meta == meta
    assert set(back.arrays) == set(named)
    for name, a in named.items():
        b = back.arrays[name]
        assert b.dtype == a.dtype and b.shape == a.shape
        assert b.tobytes() == a.tobytes()


def test_big_endian_and_strided_arrays_are_stored_by_value(tmp_path: Path) -> None:
    a = np.arange(12, dtype=">i4").reshape(3, 4)[:, ::2]
    path = tmp_path / "doc.bin"
    write_document(path, Document({"format": "t", "version": 1}, {"a": a}, {}))
    b = read_document(path, format="t", max_version=1).arrays["a"]
    assert b.dtype == np.dtype("<i4")
    np.testing.assert_array_equal(a, b)


def test_numpy_scalars_in_meta_become_numbers(tmp_path: Path) -> None:
    path = tmp_path / "doc.bin"
    meta = {"n": np.int64(3), "x": np.float32(0.5), "ok": np.bool_(True)}
    write_document(path, Document({"format": "t", "version": 1}, {}, meta))
    assert read_document(path, format="t", max_version=1).meta == {"n": 3, "x": 0.5, "ok": True}


@pytest.mark.parametrize("make", [two_triangles, square_with_hole, lambda: fan(9)])
def test_map_round_trip(tmp_path: Path, make) -> None:
    topology = make()
    validate_topology(topology)
    path = tmp_path / "m.cdtmap"
    meta = {"summary": {"cells": topology.n_cells}, "frame": {"name": "pixel"}}
    save_map(path, topology, source_sha256="ab" * 32, params={"simplify": 1.0}, meta=meta)
    back, doc = load_map(path)
    assert_same_topology(topology, back)
    assert doc.meta == meta
    assert doc.header["format"] == "cdtmap" and doc.header["version"] == cdtmap.VERSION
    assert doc.header["source_sha256"] == "ab" * 32 and doc.header["params"] == {"simplify": 1.0}
    assert doc.header["created_by"].startswith("cdt ")


def test_loaded_arrays_are_read_only(tmp_path: Path) -> None:
    path = tmp_path / "m.cdtmap"
    save_map(path, two_triangles(), source_sha256="", params={}, meta={})
    back, _ = load_map(path)
    with pytest.raises(ValueError):
        back.corners[0, 0] = 5.0


def test_reader_imports_no_heavy_library(tmp_path: Path) -> None:
    code = (
        "import sys, cdt_cli.io.cdtmap\n"
        "print(sorted(m for m in ('cv2', 'shapely', 'numba', 'scipy') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert out.stdout.strip() == "[]"


# ---------------------------------------------------------------- damaged files


@pytest.fixture(scope="module")
def map_bytes(tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("m") / "m.cdtmap"
    save_map(path, square_with_hole(), source_sha256="cd" * 32, params={"a": 1}, meta={"k": [1, 2]})
    return path.read_bytes()


def load_bytes(data: bytes, tmp_path: Path) -> Topology:
    path = tmp_path / "m.cdtmap"
    path.write_bytes(data)
    return load_map(path)[0]


def test_missing_empty_and_folder(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="no such file"):
        load_map(tmp_path / "absent.cdtmap")
    with pytest.raises(FileFormatError, match="empty"):
        load_bytes(b"", tmp_path)
    with pytest.raises(FileFormatError, match="folder"):
        load_map(tmp_path)


def test_messages_are_one_line_naming_the_file(tmp_path: Path, map_bytes: bytes) -> None:
    for data in (b"", b"\xc1garbage", map_bytes[:-3], map_bytes[:100] + b"x" + map_bytes[101:]):
        with pytest.raises(FileFormatError) as info:
            load_bytes(data, tmp_path)
        message = str(info.value)
        assert "\n" not in message and str(tmp_path / "m.cdtmap") in message


@FAST
@given(cut=st.floats(0, 1, exclude_max=True))
def test_truncated_file_is_rejected(tmp_path: Path, map_bytes: bytes, cut: float) -> None:
    with pytest.raises(FileFormatError):
        load_bytes(map_bytes[: int(cut * len(map_bytes))], tmp_path)


@FAST
@given(where=st.floats(0, 1, exclude_max=True), bit=st.integers(0, 7))
def test_flipped_bit_is_rejected(tmp_path: Path, map_bytes: bytes, where: float, bit: int) -> None:
    data = bytearray(map_bytes)
    data[int(where * len(data))] ^= 1 << bit
    with pytest.raises(FileFormatError):
        load_bytes(bytes(data), tmp_path)


def test_trailing_bytes_are_rejected(tmp_path: Path, map_bytes: bytes) -> None:
    with pytest.raises(FileFormatError, match="trailing"):
        load_bytes(map_bytes + b"\0", tmp_path)


@FAST
@given(data=st.binary(min_size=1, max_size=300))
def test_random_bytes_are_rejected(tmp_path: Path, data: bytes) -> None:
    with pytest.raises(FileFormatError):
        load_bytes(data, tmp_path)


@FAST
@given(obj=json_like)
def test_random_msgpack_is_rejected(tmp_path: Path, obj) -> None:
    with pytest.raises(FileFormatError):
        load_bytes(msgpack.packb(obj), tmp_path)


def test_hostile_lengths_do_not_allocate(tmp_path: Path) -> None:
    # A header claiming a 4 GiB binary, a 2**32-entry array and map: rejected before allocation.
    for data in (b"\xc6\xff\xff\xff\xff", b"\xdd\xff\xff\xff\xff", b"\xdf\xff\xff\xff\xff"):
        with pytest.raises(FileFormatError):
            load_bytes(data + b"\0" * 16, tmp_path)


def test_deep_nesting_is_rejected(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError):
        load_bytes(b"\x91" * 100_000 + b"\xc0", tmp_path)


def test_wrong_format_and_future_version(tmp_path: Path) -> None:
    path = tmp_path / "x.cdtinit"
    write_document(path, Document({"format": "cdtinit", "version": 1}, {}, {}))
    with pytest.raises(FileFormatError, match="'cdtinit' file, not a 'cdtmap'"):
        load_map(path)
    write_document(path, Document({"format": "cdtmap", "version": cdtmap.VERSION + 1}, {}, {}))
    with pytest.raises(FileFormatError, match="newer cdt"):
        load_map(path)


def test_older_map_version_asks_for_a_rebuild(tmp_path: Path) -> None:
    """A version-1 map stored its topology in the map's own frame: never planned on as local."""
    path = tmp_path / "old.cdtmap"
    arrays = square_with_hole().arrays()
    write_document(path, Document({"format": "cdtmap", "version": 1}, arrays, {}))
    with pytest.raises(FileFormatError, match="older cdt.*rebuild"):
        load_map(path)


def valid_payload() -> dict:
    a = np.arange(6, dtype="<i4")
    return {"arrays": {"a": {"dtype": "<i4", "shape": [2, 3], "data": a.tobytes()}}, "meta": {}}


def test_forged_file_matches_the_layout(tmp_path: Path) -> None:
    doc = read_bytes(forge({"format": "t", "version": 1}, valid_payload()), tmp_path)
    np.testing.assert_array_equal(doc.arrays["a"], np.arange(6).reshape(2, 3))
    assert encode_document(doc) == forge({"format": "t", "version": 1}, valid_payload())


@pytest.mark.parametrize("nbytes", [0, 1, 255, 256, 65_535, 65_536, 200_003])
def test_arrays_written_from_views_are_the_bytes_msgpack_packs(nbytes: int) -> None:
    """Each array goes to the file as a view of its own memory behind a bin header written
    here: the file is byte for byte msgpack's own packing of the same document, at each size
    where msgpack's bin header changes form."""
    rng = np.random.default_rng(nbytes)
    arrays = {
        "u": rng.integers(0, 256, nbytes, dtype=np.uint8),
        "f": rng.random((3, nbytes // 24 + 1)),  # a 2-d float array alongside
    }
    meta = {"stats": {"pieces": nbytes}, "frame": [1.5, None]}
    doc = Document({"format": "t", "version": 1}, arrays, meta)
    payload = {
        "arrays": {
            k: {"dtype": a.dtype.str, "shape": list(a.shape), "data": a.tobytes()}
            for k, a in arrays.items()
        },
        "meta": meta,
    }
    assert encode_document(doc) == forge({"format": "t", "version": 1}, payload)


@pytest.mark.parametrize(
    "change",
    [
        {"dtype": "|O"},
        {"dtype": ">f8"},
        {"dtype": "V4"},
        {"dtype": "<M8[s]"},
        {"dtype": "nonsense"},
        {"dtype": 5},
        {"dtype": "(2,)<i4"},
        {"shape": [3, 3]},
        {"shape": [-2, -3]},
        {"shape": [2, 3.0]},
        {"shape": "2x3"},
        {"shape": [1] * 40},
        {"data": "text"},
        {"data": None},
    ],
)
def test_bad_array_entries_are_rejected(tmp_path: Path, change: dict) -> None:
    payload = valid_payload()
    payload["arrays"]["a"].update(change)
    with pytest.raises(FileFormatError, match="array 'a'"):
        read_bytes(forge({"format": "t", "version": 1}, payload), tmp_path)


@pytest.mark.parametrize(
    "payload", [[], {"arrays": []}, {"meta": {}}, {"arrays": {"a": 1}, "meta": {}}, 7]
)
def test_bad_payloads_are_rejected(tmp_path: Path, payload) -> None:
    with pytest.raises(FileFormatError):
        read_bytes(forge({"format": "t", "version": 1}, payload), tmp_path)


@pytest.mark.parametrize(
    "header",
    [
        {"format": "t", "version": "1"},
        {"format": "t", "version": 0},
        {"format": "t", "version": True},
        {"format": 3, "version": 1},
        {"version": 1},
    ],
)
def test_bad_headers_are_rejected(tmp_path: Path, header: dict) -> None:
    with pytest.raises(FileFormatError):
        read_bytes(forge(header, valid_payload()), tmp_path)


def test_schema_checks_dtype_ndim_and_presence(tmp_path: Path) -> None:
    data = forge({"format": "t", "version": 1}, valid_payload())
    assert read_bytes(data, tmp_path, schema={"a": ("<i4", 2)}).arrays["a"].shape == (2, 3)
    for schema, problem in [
        ({"a": ("<f8", 2)}, "expected <f8"),
        ({"a": ("<i4", 1)}, "with 1"),
        ({"b": ("<i4", 1)}, "missing array 'b'"),
    ]:
        with pytest.raises(FileFormatError, match=problem):
            read_bytes(data, tmp_path, schema=schema)


def test_map_with_wrong_dtype_is_rejected(tmp_path: Path) -> None:
    arrays = square_with_hole().arrays()
    arrays["corners"] = arrays["corners"].astype(np.float32)
    path = tmp_path / "m.cdtmap"
    write_document(path, Document({"format": "cdtmap", "version": cdtmap.VERSION}, arrays, {}))
    with pytest.raises(FileFormatError, match="corners"):
        load_map(path)


def set_item(name: str, index, value):
    def change(arrays: dict[str, np.ndarray]) -> None:
        arrays[name][index] = value

    return change


def replace(name: str, make):
    def change(arrays: dict[str, np.ndarray]) -> None:
        arrays[name] = make(arrays[name])

    return change


BAD_TOPOLOGIES = {
    "corner index too large": set_item("cell_corners", 0, 8),
    "negative corner index": set_item("ring_corners", 2, -1),
    "cutline end out of range": set_item("cutlines", (0, 1), 99),
    "cutline cell out of range": set_item("cutline_cells", (1, 0), 4),
    "edge cutline out of range": set_item("cell_edge_cutline", 0, 4),
    "edge cutline below -1": set_item("cell_edge_cutline", 0, -2),
    "component out of range": set_item("cell_component", 3, 1),
    "ring component out of range": set_item("ring_component", 0, -1),
    "negative holes": set_item("component_holes", 0, -1),
    "cell_ptr not monotone": set_item("cell_ptr", 2, 3),
    "cell_ptr end wrong": set_item("cell_ptr", -1, 15),
    "cell_ptr start wrong": set_item("cell_ptr", 0, 1),
    "ring_ptr empty": replace("ring_ptr", lambda a: a[:0]),
    "ring too short": set_item("ring_ptr", 1, 2),
    "cutline cells swapped for another": set_item("cutline_cells", 0, [2, 3]),
    "cutline joins a cell to itself": set_item("cutline_cells", 0, [0, 0]),
    "cutline used three times": set_item("cell_edge_cutline", 0, 0),
    "edge does not match cutline ends": set_item("cutlines", 0, [1, 2]),
    "nan corner": set_item("corners", (2, 0), np.nan),
    "infinite bound": set_item("bounds", 2, np.inf),
    "inverted bounds": set_item("bounds", 0, 20.0),
    "reflex flags short": replace("corner_reflex", lambda a: a[:-1]),
    "cutlines wrong width": replace("cutlines", lambda a: a.reshape(-1)[:, None]),
    "cell_edge_cutline short": replace("cell_edge_cutline", lambda a: a[:-1]),
}


@pytest.mark.parametrize("change", BAD_TOPOLOGIES.values(), ids=BAD_TOPOLOGIES.keys())
def test_invalid_topology_is_rejected(tmp_path: Path, change) -> None:
    arrays = {k: v.copy() for k, v in square_with_hole().arrays().items()}
    change(arrays)
    path = tmp_path / "m.cdtmap"
    write_document(path, Document({"format": "cdtmap", "version": cdtmap.VERSION}, arrays, {}))
    with pytest.raises(FileFormatError, match="invalid topology"):
        load_map(path)


INDEX_ARRAYS = [
    "ring_ptr",
    "ring_corners",
    "ring_component",
    "cell_ptr",
    "cell_corners",
    "cell_edge_cutline",
    "cutlines",
    "cutline_cells",
    "cell_component",
]


@FAST
@given(
    name=st.sampled_from(INDEX_ARRAYS),
    where=st.floats(0, 1, exclude_max=True),
    value=st.integers(-3, 20),
)
def test_any_index_change_is_caught_or_harmless(tmp_path: Path, name, where, value) -> None:
    """A mutated index either fails to load cleanly or leaves every cell and ring usable."""
    arrays = {k: v.copy() for k, v in square_with_hole().arrays().items()}
    flat = arrays[name].reshape(-1)
    flat[int(where * flat.size)] = value
    path = tmp_path / "m.cdtmap"
    write_document(path, Document({"format": "cdtmap", "version": cdtmap.VERSION}, arrays, {}))
    try:
        t, _ = load_map(path)
    except FileFormatError:
        return
    for i in range(t.n_cells):
        assert len(t.cell_polygon(i)) >= 3
        assert t.cell_component[i] < t.n_components
    for j in range(len(t.ring_ptr) - 1):
        assert len(t.corners[t.ring(j)]) >= 3
    assert np.all(t.cutline_cells < t.n_cells)


# ---------------------------------------------------------------- atomic writes


WRITER = textwrap.dedent(
    """
    import sys
    import numpy as np
    from cdt_cli.io.container import Document, write_document
    path, value, count, size = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    x = np.full(size, value, np.int64)
    doc = Document({"format": "t", "version": 1}, {"x": x}, {"v": value})
    print("ready", flush=True)
    for _ in range(count):
        write_document(path, doc)
    """
)


def start_writer(path: Path, value: int, count: int, size: int) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path), str(value), str(count), str(size)],
        stdout=subprocess.PIPE,
        cwd=path.parent,
    )
    assert proc.stdout.readline().strip() == b"ready"
    return proc


def assert_whole(path: Path, allowed: set[int]) -> None:
    doc = read_document(path, format="t", max_version=1)
    assert doc.meta["v"] in allowed
    assert np.all(doc.arrays["x"] == doc.meta["v"])


@pytest.mark.parametrize("old", [False, True], ids=["no-old-file", "old-file"])
def test_killed_writer_leaves_no_torn_file(tmp_path: Path, old: bool) -> None:
    path = tmp_path / "big.bin"
    if old:
        write_document(
            path, Document({"format": "t", "version": 1}, {"x": np.ones(10, np.int64)}, {"v": 1})
        )
    rng = np.random.default_rng(7)
    for _ in range(4):
        proc = start_writer(path, 2, 1000, 4_000_000)  # 32 MB per write
        time.sleep(float(rng.uniform(0.0, 0.4)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if path.exists():
            assert_whole(path, {1, 2})
        else:
            assert not old


def test_concurrent_writers_never_tear(tmp_path: Path) -> None:
    path = tmp_path / "shared.bin"
    writers = [start_writer(path, v, 15, 500_000) for v in (3, 4)]
    reads = 0
    while any(w.poll() is None for w in writers):
        if path.exists():
            assert_whole(path, {3, 4})
            reads += 1
    assert all(w.returncode == 0 for w in writers)
    assert_whole(path, {3, 4})
    assert reads > 0
    assert [p.name for p in tmp_path.iterdir()] == ["shared.bin"]


def test_failed_write_keeps_old_file_and_no_temp(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "doc.bin"
    old = Document({"format": "t", "version": 1}, {"x": np.arange(3)}, {"v": 1})
    write_document(path, old)
    before = path.read_bytes()

    def broken_fsync(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(container.os, "fsync", broken_fsync)
    with pytest.raises(CdtError, match="No space left"):
        write_document(path, Document({"format": "t", "version": 1}, {"x": np.arange(9)}, {"v": 2}))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["doc.bin"]


def test_unwritable_targets_raise_cdt_error(tmp_path: Path) -> None:
    doc = Document({"format": "t", "version": 1}, {}, {})
    with pytest.raises(CdtError, match="cannot write"):
        write_document(tmp_path / "no" / "such" / "folder.bin", doc)
    (tmp_path / "dir").mkdir()
    (tmp_path / "dir" / "inside").touch()
    with pytest.raises(CdtError, match="cannot write"):
        write_document(tmp_path / "dir", doc)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir"]


@pytest.mark.parametrize(
    "doc",
    [
        Document({"version": 1}, {}, {}),
        Document({"format": "t", "version": 0}, {}, {}),
        Document({"format": "t", "version": 1, "sha256": b""}, {}, {}),
        Document({"format": "t", "version": 1}, {"a": np.array(["text"])}, {}),
        Document({"format": "t", "version": 1}, {}, {"obj": object()}),
    ],
)
def test_unstorable_documents_are_refused_before_writing(tmp_path: Path, doc: Document) -> None:
    with pytest.raises((ValueError, TypeError)):
        write_document(tmp_path / "doc.bin", doc)
    assert list(tmp_path.iterdir()) == []
