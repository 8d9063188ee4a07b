"""Robustness: speckle, huge images, hostile coordinates and geometry, damaged and hostile files,
concurrent and killed writers. Every bad input is one line on stderr, exit 2, no output file."""

from __future__ import annotations

import json
import os
import resource
import signal
import struct
import subprocess
import time
from pathlib import Path

import cv2
import msgpack
import numpy as np
import oracle
import pytest
import shapely
from cli_run import CDT, error_line, run_cli
from data_paths import data_file
from raster_check import path_crosses_blocked

from cdt_cli.api import build_map, load_init, load_map
from cdt_cli.errors import CdtError
from cdt_cli.geometry.occupancy import close_blocked
from cdt_cli.io import cdtinit, cdtmap
from cdt_cli.io.container import Document, encode_document
from cdt_cli.io.readers import read_source

REPO = Path(__file__).resolve().parents[1]
WILLOW = data_file("ros/willow_garage/willow-2010-02-18-0.10.yaml")
MAZE = REPO / "maps" / "maze.png"


def _one_line_error(code: int, err: str) -> str:
    """The error line (after the usage line for a usage error), exit 2, no traceback."""
    return error_line(code, err)


def _speckle(n: int, seed: int, density: float = 0.02) -> np.ndarray:
    """White image with one-pixel obstacles scattered at random, plus a wall."""
    rng = np.random.default_rng(seed)
    img = np.full((n, n), 255, np.uint8)
    img[rng.random((n, n)) < density] = 0
    img[n // 4 : 3 * n // 4, n // 2] = 0
    return img


def _png(path: Path, img: np.ndarray) -> Path:
    cv2.imwrite(str(path), img)
    return path


def _max_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# --- 1. --close ----------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [1, 2, 3, 5])
def test_closing_only_adds_obstacle(radius):
    rng = np.random.default_rng(radius)
    blocked = rng.random((90, 130)) < 0.08
    closed = close_blocked(blocked, radius)
    assert closed.shape == blocked.shape and closed.dtype == bool
    assert np.all(closed[blocked]), "a blocked pixel became free"
    assert closed.sum() > blocked.sum()


def test_closing_treats_the_outside_as_obstacle():
    blocked = np.zeros((20, 20), bool)
    blocked[:, 1] = True  # a wall one free pixel away from the left border
    closed = close_blocked(blocked, 1)
    assert closed[:, 0].all(), "the 1-px gap between wall and border stays open"
    # (the image's corner pixels are notches of the outside: closing fills them)
    assert not closed[1:-1, 3:].any(), "closing reached free space far from any obstacle"


def test_close_merges_speckle_into_fewer_obstacles(tmp_path):
    png = _png(tmp_path / "speckle.png", _speckle(200, 1, density=0.08))
    plain = build_map(png).meta["summary"]
    closed = build_map(png, close=2)
    assert closed.meta["summary"]["holes"] < plain["holes"] / 2
    assert closed.meta["params"]["close"] == 2


def test_closed_map_plans_conservatively_on_the_original_raster(tmp_path):
    img = _speckle(120, 2, density=0.05)
    png = _png(tmp_path / "speckle.png", img)
    original = read_source(png).occupied
    m = build_map(png, close=2)
    t = m.topology
    rng = np.random.default_rng(0)
    cells = rng.choice(t.n_cells, 12)
    pts = [t.corners[t.cell_corners[t.cell_ptr[c] : t.cell_ptr[c + 1]]].mean(axis=0) for c in cells]
    init = m.set_init(pts[0])
    answered = [r for r in init.get_goals(pts[1:]) if r.reachable]
    assert answered
    for r in answered:
        assert not path_crosses_blocked(original, r.path), r.path.tolist()


def test_speckle_without_close_matches_the_oracle(tmp_path):
    png = _png(tmp_path / "speckle.png", _speckle(48, 3, density=0.04))
    m = build_map(png, simplify=0)
    # the oracle's free space is the raster's free pixels, and the points are drawn in it
    polys = oracle.pixel_polygons(read_source(png).occupied)
    big = max(polys, key=lambda p: p.area)
    rng = np.random.default_rng(5)
    pts = []
    while len(pts) < 6:
        p = rng.uniform(0, 48, 2)
        if big.contains(shapely.Point(p)):
            pts.append(tuple(p))
    init = m.set_init(pts[0])
    want = oracle.shortest_lengths(polys, pts[0], pts[1:])
    got = init.distances(np.array(pts[1:]))
    assert np.all(np.isfinite(want))
    assert got == pytest.approx(want, rel=1e-9)


def test_close_is_refused_where_it_means_nothing(tmp_path):
    gj = tmp_path / "box.geojson"
    gj.write_text(json.dumps(_collection([[0, 0], [10, 0], [10, 10], [0, 10]], [])))
    for args in ([gj, "--close", "2"], [MAZE, "--close", "-1"], [MAZE, "--close", "1000"]):
        out = tmp_path / "o.cdtmap"
        line = _one_line_error(*run_cli("build-map", *args, "-o", out)[::2])
        assert "close" in line and not out.exists()


def test_close_on_a_real_slam_map_removes_holes_and_cells():
    plain = build_map(WILLOW).meta["summary"]
    closed = build_map(WILLOW, close=2).meta["summary"]
    assert closed["holes"] < plain["holes"] and closed["cells"] < plain["cells"]


# --- 2. --max-pixels -------------------------------------------------------------------------


def _huge_headers(w: int, h: int) -> dict[str, bytes]:
    """Tiny files whose headers declare a w x h image (no pixel data follows)."""
    ihdr = struct.pack(">II5B", w, h, 8, 0, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + ihdr + b"\0" * 4
    bmp = b"BM" + b"\0" * 12 + struct.pack("<Iii", 40, w, h) + b"\0" * 40
    tif = b"II*\x00" + struct.pack("<IH", 8, 2) + struct.pack("<HHII", 256, 4, 1, w)
    tif += struct.pack("<HHII", 257, 4, 1, h) + b"\0" * 8
    sof = b"\xff\xc0" + struct.pack(">HBHH", 11, 8, h, w) + b"\x01\x01\x11\x00"
    return {
        ".png": png,
        ".bmp": bmp,
        ".pgm": f"P5\n# made by hand\n{w} {h}\n255\n".encode(),
        ".tif": tif,
        ".jpg": b"\xff\xd8" + b"\xff\xe0\x00\x04ab" + sof,
    }


@pytest.mark.parametrize("suffix", [".png", ".bmp", ".pgm", ".tif", ".jpg"])
def test_huge_image_is_refused_from_its_header(tmp_path, suffix):
    f = tmp_path / f"huge{suffix}"
    f.write_bytes(_huge_headers(40000, 30000)[suffix])
    before = _max_rss_mb()
    with pytest.raises(CdtError, match="max-pixels"):
        read_source(f)
    assert _max_rss_mb() - before < 50, "memory grew while refusing"


def test_max_pixels_option(tmp_path):
    out = tmp_path / "o.cdtmap"
    line = _one_line_error(*run_cli("build-map", MAZE, "--max-pixels", "999999", "-o", out)[::2])
    assert "1,000,000 pixels" in line and not out.exists()
    for bad in ("0", "-5", "many"):
        code, _, err = run_cli("build-map", MAZE, "--max-pixels", bad, "-o", out)
        assert code == 2 and not out.exists(), err
    assert run_cli("build-map", MAZE, "--max-pixels", "1000000", "-q", "-o", out)[0] == 0
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), cv2.imread(str(MAZE), cv2.IMREAD_UNCHANGED))
    for suffix in (".bmp", ".pgm", ".tif"):  # sizes read from each header, not after decoding
        f = tmp_path / f"maze{suffix}"
        cv2.imwrite(str(f), cv2.imread(str(MAZE), cv2.IMREAD_UNCHANGED))
        with pytest.raises(CdtError, match="max-pixels"):
            read_source(f, max_pixels=10)


def test_huge_movingai_and_yaml_image_are_refused(tmp_path):
    grid = tmp_path / "huge.map"
    grid.write_text("type octile\nheight 100000\nwidth 100000\nmap\n....\n")
    with pytest.raises(CdtError, match="max-pixels"):
        read_source(grid)
    (tmp_path / "huge.png").write_bytes(_huge_headers(30000, 30000)[".png"])
    yml = tmp_path / "huge.yaml"
    yml.write_text(
        "image: huge.png\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    with pytest.raises(CdtError, match="max-pixels"):
        read_source(yml)


def test_device_as_map_or_yaml_image_is_refused(tmp_path):
    yml = tmp_path / "dev.yaml"
    yml.write_text(
        "image: /dev/zero\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    for f in (Path("/dev/zero"), yml):
        if not Path("/dev/zero").exists():
            pytest.skip("no /dev/zero")
        with pytest.raises(CdtError, match="regular file"):
            read_source(f)


# --- 3. coordinates and geometry -----------------------------------------------------------


@pytest.fixture(scope="module")
def maze_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("maze")
    m = build_map(MAZE)
    m.save(d / "maze.cdtmap")
    t = m.topology
    start = t.corners[t.cell_corners[t.cell_ptr[0] : t.cell_ptr[1]]].mean(axis=0).tolist()
    m.set_init(start).save(d / "maze.cdtinit")
    return d, start


BAD_NUMBERS = [("nan", "5"), ("5", "inf"), ("-inf", "1"), ("1e999", "2"), ("x", "2"), ("0x1", "2")]


@pytest.mark.parametrize("xy", BAD_NUMBERS)
def test_non_finite_or_non_numeric_start_and_goal(maze_files, tmp_path, xy):
    d, start = maze_files
    out = tmp_path / "s.cdtinit"
    line = _one_line_error(*run_cli("set-init", d / "maze.cdtmap", "--start", *xy, "-o", out)[::2])
    assert "start" in line and not out.exists()
    line = _one_line_error(*run_cli("get-goal", d / "maze.cdtinit", "--goal", *xy)[::2])
    assert "goal" in line
    goals = tmp_path / "goals.txt"
    goals.write_text(f"{start[0]} {start[1]}\n{xy[0]},{xy[1]}\n")
    line = _one_line_error(*run_cli("get-goal", d / "maze.cdtinit", "--goals", goals)[::2])
    assert "goals.txt:2" in line


def test_start_and_goal_on_obstacle_edges_and_vertices_are_free():
    img = np.full((40, 40), 255, np.uint8)
    img[10:30, 15:25] = 0
    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"edge-{os.getpid()}.png"
    occ = read_source(_png(path, img)).occupied
    m = build_map(path, simplify=0)
    path.unlink()
    on_boundary = [(15, 10), (25, 30), (15, 20), (20, 10), (25, 10), (15, 30)]
    for s in on_boundary:
        init = m.set_init(s)
        for r in init.get_goals([g for g in on_boundary if g != s]):
            assert r.reachable and r.error is None
            assert r.path[0].tolist() == list(s) and r.path[-1].tolist() == list(r.goal)
            assert not path_crosses_blocked(occ, r.path)
            assert np.hypot(*np.diff(r.path, axis=0).T).sum() == pytest.approx(r.length)


def test_one_pixel_corridor_maze_plans_with_the_default_simplify(tmp_path):
    img = np.zeros((41, 41), np.uint8)
    img[1, 1:40] = 255  # a serpentine corridor one pixel wide
    for k, row in enumerate(range(1, 40, 2)):
        img[row, 1:40] = 255
        col = 39 if k % 2 == 0 else 1
        img[row : row + 3, col] = 255
    img[40, :] = 0
    png = _png(tmp_path / "corridor.png", img)
    occ = read_source(png).occupied
    m = build_map(png)
    assert m.topology.n_components == 1
    # the default simplify may trim a dead end (all of a 1-px corridor is within EPS of an
    # obstacle); the corridors that lead somewhere stay whole
    init = m.set_init((25.5, 1.5))
    r = init.get_goal((25.5, 39.5))
    assert r.reachable and not path_crosses_blocked(occ, r.path)
    assert r.length > 18 * 37, "the path must wind through every turn of the corridor"


def _feature(role: str, rings) -> dict:
    return {
        "type": "Feature",
        "properties": {"role": role},
        "geometry": {"type": "Polygon", "coordinates": [[*r, r[0]] for r in rings]},
    }


def _collection(boundary, obstacles) -> dict:
    feats = [_feature("boundary", [boundary])] + [_feature("obstacle", [o]) for o in obstacles]
    return {"type": "FeatureCollection", "features": feats}


def _geojson_map(tmp_path: Path, name: str, obstacles) -> tuple[Path, list]:
    f = tmp_path / f"{name}.geojson"
    f.write_text(json.dumps(_collection([[0, 0], [20, 0], [20, 20], [0, 20]], obstacles)))
    return f, read_source(f).free_space


GEOMETRY_CASES = {
    "coincident vertices": [[[5, 5], [5, 5], [10, 5], [10, 5], [10, 10], [5, 10], [5, 10]]],
    "collinear vertices": [[[5, 5], [7, 5], [8, 5], [10, 5], [10, 10], [7.5, 10], [5, 10]]],
    "self-intersecting": [[[5, 5], [12, 12], [12, 5], [5, 12]]],
    "overlapping": [[[4, 4], [10, 4], [10, 10], [4, 10]], [[8, 8], [14, 8], [14, 14], [8, 14]]],
    "touching along an edge": [
        [[4, 4], [9, 4], [9, 9], [4, 9]],
        [[9, 4], [14, 4], [14, 9], [9, 9]],
    ],
    "touching at a corner": [
        [[4, 4], [10, 4], [10, 10], [4, 10]],
        [[10, 10], [16, 10], [16, 16], [10, 16]],
    ],
}


@pytest.mark.parametrize("case", list(GEOMETRY_CASES))
def test_degenerate_geojson_obstacles_plan_like_the_oracle(tmp_path, case):
    f, free = _geojson_map(tmp_path, case.replace(" ", "_"), GEOMETRY_CASES[case])
    m = build_map(f)
    polys = list(shapely.get_parts(free))
    start, goals = (1, 1), [(19, 19), (19, 1), (1, 19), (15, 5), (5, 15)]
    want = oracle.shortest_lengths(polys, start, goals)
    init = m.set_init(start)
    got = init.distances(np.array(goals, float))
    assert got == pytest.approx(want, rel=1e-9)
    for r in init.get_goals(goals):
        assert oracle.path_is_valid(polys, [tuple(p) for p in r.path])


def test_obstacles_touching_at_a_corner_never_leak(tmp_path):
    # two squares meeting at (10, 10): from just below-left of the pinch to just above-right of
    # it, the straight line through the corner is blocked, so the path goes round an obstacle
    f, free = _geojson_map(tmp_path, "pinch", GEOMETRY_CASES["touching at a corner"])
    m = build_map(f)
    a, b = (10, 10.5), (10.5, 10)
    assert m.locate([a])[0] >= 0 and m.locate([b])[0] >= 0
    r = m.set_init((9.5, 10.5)).get_goal((10.5, 9.5))
    assert r.reachable and r.length > 6, "a path squeezed through the touching corner"
    polys = list(shapely.get_parts(free))
    assert oracle.path_is_valid(polys, [tuple(p) for p in r.path])


# --- 4. damaged, wrong, future and hostile files --------------------------------------------


def _expect_file_error(args: list, out: Path | None = None) -> str:
    code, _, err = run_cli(*args)
    line = _one_line_error(code, err)
    assert out is None or not out.exists()
    return line


def test_every_truncation_of_a_map_and_init_file_is_refused(tmp_path):
    img = np.full((12, 12), 255, np.uint8)
    img[4:7, 4:7] = 0
    m = build_map(_png(tmp_path / "tiny.png", img))
    m.save(tmp_path / "tiny.cdtmap")
    m.set_init((1, 1)).save(tmp_path / "tiny.cdtinit")
    for name, loader in (("tiny.cdtmap", load_map), ("tiny.cdtinit", load_init)):
        data = (tmp_path / name).read_bytes()
        cut = tmp_path / f"cut{Path(name).suffix}"
        for n in range(len(data)):
            cut.write_bytes(data[:n])
            with pytest.raises(CdtError):
                loader(cut, **({"map_path": tmp_path / "tiny.cdtmap"} if "init" in name else {}))
        for n in (0, 1, len(data) // 2, len(data) - 1):  # the CLI says so in one line
            cut.write_bytes(data[:n])
            cmd = (
                ["info", cut]
                if "map" in name
                else ["get-goal", cut, "--goal", "2", "2", "--map", tmp_path / "tiny.cdtmap"]
            )
            _expect_file_error(cmd)


def test_bit_flips_anywhere_are_refused(maze_files, tmp_path):
    d, start = maze_files
    data = (d / "maze.cdtmap").read_bytes()
    rng = np.random.default_rng(7)
    bad = tmp_path / "flip.cdtmap"
    positions = sorted(set(rng.integers(0, len(data), 60).tolist()) | {0, len(data) - 1})
    for pos in positions:
        flipped = bytearray(data)
        flipped[pos] ^= 1 << int(rng.integers(8))
        bad.write_bytes(bytes(flipped))
        with pytest.raises(CdtError):
            load_map(bad)
    line = _expect_file_error(["info", bad])
    assert "flip.cdtmap" in line
    code, _, err = run_cli(
        "set-init", bad, "--start", *map(str, start), "-o", tmp_path / "s.cdtinit"
    )
    _one_line_error(code, err)
    assert not (tmp_path / "s.cdtinit").exists()


def test_wrong_format_future_version_and_foreign_init(maze_files, tmp_path):
    d, start = maze_files
    # an init file where a map is expected, and the reverse
    wrong = tmp_path / "wrong.cdtmap"
    wrong.write_bytes((d / "maze.cdtinit").read_bytes())
    assert "cdtinit" in _expect_file_error(["info", wrong])
    wrong_init = tmp_path / "wrong.cdtinit"
    wrong_init.write_bytes((d / "maze.cdtmap").read_bytes())
    _expect_file_error(["get-goal", wrong_init, "--goal", "1", "1"])
    # a PNG named .cdtmap
    png_named = tmp_path / "png.cdtmap"
    png_named.write_bytes(MAZE.read_bytes())
    _expect_file_error(["info", png_named])
    # a newer version
    doc = cdtmap.load_map(d / "maze.cdtmap")[1]
    future = tmp_path / "future.cdtmap"
    future.write_bytes(
        encode_document(Document({**doc.header, "version": 99}, dict(doc.arrays), doc.meta))
    )
    assert "newer" in _expect_file_error(["info", future])
    # an init made for another map, used with --map
    other = tmp_path / "other.cdtmap"
    build_map(REPO / "maps" / "trap.png").save(other)
    line = _expect_file_error(["get-goal", d / "maze.cdtinit", "--goal", "5", "5", "--map", other])
    assert "another map" in line
    out = tmp_path / "x.cdtinit"
    _expect_file_error(["set-init", d / "maze.cdtinit", "--start", "1", "1", "-o", out], out)


def _map_doc(maze_files) -> Document:
    d, _ = maze_files
    return cdtmap.load_map(d / "maze.cdtmap")[1]


def _hostile_maps(doc: Document) -> dict[str, Document]:
    """Hand-built documents with valid checksums but contents the planner must not trust."""
    arrays = {k: np.array(v) for k, v in doc.arrays.items()}

    def variant(**changes) -> Document:
        return Document(dict(doc.header), {**arrays, **changes}, dict(doc.meta))

    n = len(arrays["corners"])
    far = arrays["cell_corners"].copy()
    far[3] = n + 10**6
    neg = arrays["ring_corners"].copy()
    neg[0] = -1
    cut = arrays["cutlines"].copy()
    cut[0, 0] = n
    nan = arrays["corners"].copy()
    nan[0, 0] = np.nan
    ptr = arrays["cell_ptr"].copy()
    ptr[-1] += 5
    return {
        "cell corner out of range": variant(cell_corners=far),
        "negative ring corner": variant(ring_corners=neg),
        "cutline end out of range": variant(cutlines=cut),
        "NaN corner": variant(corners=nan),
        "pointer past the end": variant(cell_ptr=ptr),
        "wrong dtype": variant(corners=arrays["corners"].astype(np.float32)),
        "wrong ndim": variant(corners=arrays["corners"].ravel()),
        "missing array": Document(
            dict(doc.header), {k: v for k, v in arrays.items() if k != "cutlines"}, {}
        ),
    }


@pytest.mark.parametrize(
    "case",
    [
        "cell corner out of range",
        "negative ring corner",
        "cutline end out of range",
        "NaN corner",
        "pointer past the end",
        "wrong dtype",
        "wrong ndim",
        "missing array",
    ],
)
def test_hand_built_hostile_map_is_rejected(maze_files, tmp_path, case):
    f = tmp_path / "hostile.cdtmap"
    f.write_bytes(encode_document(_hostile_maps(_map_doc(maze_files))[case]))
    with pytest.raises(CdtError):
        load_map(f)
    _expect_file_error(["info", f])


def _raw_file(header: dict, payload: bytes) -> bytes:
    """A container file with a correct length and checksum around arbitrary payload bytes."""
    import hashlib

    head = {**header, "payload_bytes": len(payload), "sha256": bytes(32)}
    packed = bytearray(msgpack.packb(head, use_bin_type=True))
    digest = hashlib.sha256(packed)
    digest.update(payload)
    packed[-32:] = digest.digest()
    return bytes(packed) + payload


def test_huge_declared_lengths_are_rejected_in_bounded_memory(maze_files, tmp_path):
    header = dict(_map_doc(maze_files).header)
    huge_bin = b"\x82\xa6arrays\x81\xa7corners\x83\xa5dtype\xa3<f8\xa5shape\x92\xce\xff\xff"
    huge_bin += b"\xff\xff\x02\xa4data\xc6\xff\xff\xff\xf0"
    files = {
        # a header declaring a 4 GB string / map / array
        "header str": b"\xdb\xff\xff\xff\xf0abc",
        "header map": b"\xdf\xff\xff\xff\xf0",
        "header array": b"\xdd\xff\xff\xff\xf0\x01",
        "header bin": b"\x81\xa6format\xc6\xff\xff\xff\xf0",
        # a valid header and checksum around a payload declaring a 4 GB array
        "payload bin": _raw_file(header, huge_bin),
        # a shape of 2**40 elements with 16 bytes of data
        "payload shape": _raw_file(
            header,
            msgpack.packb(
                {
                    "arrays": {
                        "corners": {"dtype": "<f8", "shape": [2**20, 2**20, 2], "data": b"\0" * 16}
                    },
                    "meta": {},
                },
                use_bin_type=True,
            ),
        ),
    }
    before = _max_rss_mb()
    for name, data in files.items():
        f = tmp_path / "huge.cdtmap"
        f.write_bytes(data)
        with pytest.raises(CdtError):
            load_map(f)
        assert _max_rss_mb() - before < 50, f"{name}: memory grew"
    _expect_file_error(["info", f])


def test_hostile_init_is_rejected_before_use(maze_files, tmp_path):
    d, _ = maze_files
    doc = cdtinit.load_init(d / "maze.cdtinit")
    arrays = {k: np.array(v) for k, v in doc.arrays.items()}
    big = arrays["cand_root"].copy()
    big[0] = 10**8
    par = arrays["parent"].copy()
    par[0] = -7
    sc = arrays["start_cells"].copy()
    sc[0] = 10**6
    ptr = arrays["cand_ptr"].copy()
    ptr[1] = ptr[-1] + 3
    cases = {
        "candidate root": {"cand_root": big},
        "parent": {"parent": par},
        "start cell": {"start_cells": sc},
        "candidate pointers": {"cand_ptr": ptr},
        "NaN table": {"cand_table": np.full_like(arrays["cand_table"], np.nan)},
        "dtype": {"g": arrays["g"].astype(np.float32)},
    }
    for name, change in cases.items():
        f = tmp_path / "hostile.cdtinit"
        f.write_bytes(encode_document(Document(dict(doc.header), {**arrays, **change}, doc.meta)))
        with pytest.raises(CdtError):
            load_init(f, map_path=d / "maze.cdtmap")
        code, out, err = run_cli("get-goal", f, "--goal", "5", "5", "--map", d / "maze.cdtmap")
        _one_line_error(code, err)
        assert out == "", name


# --- 5. concurrent and killed writers -------------------------------------------------------


def _cdt(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [*CDT, *map(str, args)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _intact_or_absent(out: Path) -> None:
    if out.exists():
        code, _, err = run_cli("info", out)
        assert code == 0, err


def test_two_writers_of_the_same_output_leave_a_whole_file(tmp_path):
    out = tmp_path / "same.cdtmap"
    procs = [
        _cdt("build-map", REPO / "maps" / name, "-q", "-o", out)
        for name in ("maze.png", "trap.png")
    ]
    for p in procs:
        assert p.wait(timeout=120) == 0, p.stderr.read().decode()
    code, stdout, err = run_cli("info", out, "--json")
    assert code == 0, err
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")]


def test_a_killed_writer_never_leaves_a_torn_file(tmp_path):
    out = tmp_path / "killed.cdtmap"
    src = REPO / "maps" / "cluttered.png"
    for delay in (0.3, 0.8, 1.5, 2.5):
        p = _cdt("build-map", src, "-q", "-o", out)
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
        _intact_or_absent(out)
    p = _cdt("build-map", src, "-q", "-o", out)
    assert p.wait(timeout=120) == 0
    _intact_or_absent(out)
    assert out.exists()
