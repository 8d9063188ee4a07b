"""Hostile input and the plan cache (issue 13): no silent wrong answer, no deleted file, no
unbounded read, no internal error. Each case is built in a temporary folder."""

from __future__ import annotations

import json
import os
import resource
import stat
import struct
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import error_line, run_cli

from cdt_cli import api
from cdt_cli.cli.plan_cache import DEFAULT_MAX_BYTES, EVICT_GRACE_SECONDS, parse_size
from cdt_cli.errors import CdtError
from cdt_cli.io import cdtmap
from cdt_cli.io.container import read_document, write_document
from cdt_cli.io.readers import read_source

REPO = Path(__file__).resolve().parents[1]
START, GOAL = ("--start", "5", "17"), ("--goal", "35", "35")


def one_error(code: int, err: str) -> str:
    """The single ``cdt: error:`` line of a refused run (exit 2, no traceback; a usage error
    has the usage line before it)."""
    return error_line(code, err)


def run_limited(args: list, *, mem_mb: int = 1500, stdin=None, timeout: float = 60, **kw):
    """``cdt args`` in a subprocess whose address space is capped (bounded memory)."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (mem_mb << 20, mem_mb << 20))

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("CDT_DEBUG", None)
    return subprocess.run(
        [sys.executable, "-m", "cdt_cli", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        preexec_fn=limit,
        stdin=stdin,
        timeout=timeout,
        **kw,
    )


def rooms_image(box: tuple[slice, slice] = (slice(10, 25), slice(15, 22))) -> np.ndarray:
    """60 x 40: a room with a box obstacle, and a walled-off second room."""
    img = np.full((40, 60), 255, np.uint8)
    img[:, 40:42] = 0
    img[box] = 0
    return img


@pytest.fixture()
def rooms(tmp_path: Path) -> Path:
    cv2.imwrite(str(tmp_path / "rooms.png"), rooms_image())
    cv2.imwrite(str(tmp_path / "other.png"), rooms_image((slice(28, 40), slice(0, 30))))
    return tmp_path


def plan(d: Path, *args: str, src: str = "rooms.png") -> tuple[int, str, str]:
    return run_cli("plan", d / src, "--cache-dir", d / "cache", *args)


def lengths(out: str) -> list[float | None]:
    return [json.loads(line)["length"] for line in out.splitlines()]


def expected_lengths(image: Path, start, goals) -> list[float]:
    init = api.build_map(image).set_init(start)
    return [r.length for r in init.get_goals(goals)]


# --- wrong answers ------------------------------------------------------------------------


def test_cache_rebuilds_a_valid_map_of_another_input_copied_into_an_entry(rooms):
    args = (*START, *GOAL, "--goal", "30", "5", "--format", "jsonl")
    code, out, _ = plan(rooms, *args)
    assert code == 0
    want = expected_lengths(rooms / "rooms.png", (5, 17), [(35, 35), (30, 5)])
    assert lengths(out) == pytest.approx(want, rel=1e-12)
    # a valid map of another image, with its own valid init, put into the entry
    entry = next((rooms / "cache").glob("*/map.cdtmap")).parent
    other = api.build_map(rooms / "other.png")
    other.save(entry / "map.cdtmap")
    init_file = next(entry.glob("init-*.cdtinit"))
    other.set_init((5, 17)).save(init_file)
    assert expected_lengths(rooms / "other.png", (5, 17), [(35, 35)]) != pytest.approx(want[:1])
    code, out, err = plan(rooms, *args)
    assert code == 0 and lengths(out) == pytest.approx(want, rel=1e-12)
    assert err.count("does not match") == 1 and "another input" in err
    code, out, err = plan(rooms, *args)  # repaired
    assert code == 0 and "map and SetInit from the cache" in err
    assert lengths(out) == pytest.approx(want, rel=1e-12)


def test_cache_rebuilds_an_init_of_another_start(rooms):
    # two goals: a SetInit is made and cached (one goal is searched point to point)
    args = (*START, *GOAL, "--goal", "30", "5", "--format", "jsonl")
    assert plan(rooms, *args)[0] == 0
    entry = next((rooms / "cache").glob("*/map.cdtmap")).parent
    m = api.load_map(entry / "map.cdtmap")
    m.set_init((30, 35)).save(next(entry.glob("init-*.cdtinit")))  # same map, other start
    code, out, err = plan(rooms, *args)
    assert code == 0 and "does not match" in err
    want = expected_lengths(rooms / "rooms.png", (5, 17), [(35, 35), (30, 5)])
    assert lengths(out) == pytest.approx(want)


def test_cache_rebuilds_a_map_built_with_other_options(rooms):
    args = (*START, *GOAL, "--goal", "30", "5", "--format", "jsonl", "--inflate", "2")
    assert plan(rooms, *args)[0] == 0
    entry = next((rooms / "cache").glob("*/map.cdtmap")).parent
    m = api.build_map(rooms / "rooms.png")  # same input, inflate 0
    m.save(entry / "map.cdtmap")
    m.set_init((5, 17)).save(next(entry.glob("init-*.cdtinit")))
    code, out, err = plan(rooms, *args)
    assert code == 0 and "inflate" in err
    init = api.build_map(rooms / "rooms.png", inflate=2).set_init((5, 17))
    want = [init.get_goal(g).length for g in ((35, 35), (30, 5))]
    assert lengths(out) == pytest.approx(want, rel=1e-12)


def test_a_map_re_signed_with_another_maps_id_is_refused(rooms):
    a, b = api.build_map(rooms / "rooms.png"), api.build_map(rooms / "other.png")
    a.save(rooms / "a.cdtmap")
    a.set_init((5, 17)).save(rooms / "a.cdtinit")
    b.save(rooms / "b.cdtmap")
    doc = read_document(rooms / "b.cdtmap", format="cdtmap", max_version=cdtmap.VERSION)
    doc.meta["map_id"] = a.map_id
    doc.header["source_sha256"] = a.meta["source"]["sha256"]
    write_document(rooms / "b.cdtmap", doc)  # a valid file, claiming to be map a
    assert api.load_map(rooms / "b.cdtmap").map_id != a.map_id
    code, _, err = run_cli("get-goal", rooms / "a.cdtinit", "--map", rooms / "b.cdtmap", *GOAL)
    assert "made for another map" in one_error(code, err)
    assert run_cli("get-goal", rooms / "a.cdtinit", "--map", rooms / "a.cdtmap", *GOAL)[0] == 0


def _collection(*features) -> str:
    return json.dumps({"type": "FeatureCollection", "features": list(features)})


def _polygon(rings, role=None) -> dict:
    props = {} if role is None else {"role": role}
    return {
        "type": "Feature",
        "properties": props,
        "geometry": {"type": "Polygon", "coordinates": rings},
    }


SQUARE = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]


@pytest.mark.parametrize(
    "hole",
    [
        [[12, 2], [15, 2], [15, 5], [12, 5], [12, 2]],  # beside the shell
        [[-5, -5], [20, -5], [20, 20], [-5, 20], [-5, -5]],  # around the shell
        [[8, 4], [14, 4], [14, 6], [8, 6], [8, 4]],  # across its edge
    ],
)
def test_geojson_hole_not_inside_its_shell_is_refused(tmp_path, hole):
    f = tmp_path / "m.geojson"
    f.write_text(_collection(_polygon([SQUARE, hole], "boundary")))
    line = one_error(*run_cli("build-map", f, "-o", tmp_path / "m.cdtmap")[::2])
    assert "feature 0" in line and "hole 1" in line and "not inside its shell" in line
    assert not (tmp_path / "m.cdtmap").exists()


def test_geojson_hole_inside_its_shell_is_an_obstacle(tmp_path):
    f = tmp_path / "m.geojson"
    hole = [[4, 0], [6, 0], [6, 8], [4, 8], [4, 0]]  # touches the shell along y = 0
    f.write_text(_collection(_polygon([SQUARE, hole], "boundary")))
    init = api.build_map(f).set_init((1, 1))
    r = init.get_goal((9, 1))
    assert r.reachable and r.length == pytest.approx(2 * np.hypot(3, 7) + 2, rel=1e-12)


@pytest.mark.parametrize("role", [None, "Obstacle", ["obstacle"], 7, "wall"])
def test_geojson_polygon_without_a_known_role_is_an_error(tmp_path, role):
    f = tmp_path / "m.geojson"
    wall = [[4, 0], [6, 0], [6, 8], [4, 8], [4, 0]]
    f.write_text(_collection(_polygon([SQUARE], "boundary"), _polygon([wall], role)))
    line = one_error(*run_cli("build-map", f, "-o", tmp_path / "m.cdtmap")[::2])
    assert "feature 1" in line and "'boundary', 'obstacle', 'free'" in line


def test_geojson_features_that_are_not_polygons_need_no_role(tmp_path):
    line = {
        "type": "Feature",
        "properties": {},
        "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 1]]},
    }
    f = tmp_path / "m.geojson"
    f.write_text(_collection(_polygon([SQUARE], "boundary"), line))
    assert api.build_map(f).topology.n_cells >= 1


@pytest.mark.parametrize("maxval", [1, 100, 1000, 4095, 255, 65535])
def test_pgm_maxval_is_normalised_as_nav2_does(tmp_path, maxval):
    # shades k/10 of maxval; nav2 (images without YAML): free iff occupancy 1 - shade < 0.25,
    # i.e. shade > 0.75; every other pixel is occupied or unknown, both blocked by default
    rng = np.random.default_rng(maxval)
    shade = rng.integers(0, 11, size=(30, 40)) / 10
    shade[0:5, 0:5] = 1.0  # some free space for sure
    value = np.round(shade * maxval).astype(np.int64)
    kind, sample = (b"P5", ">u2" if maxval > 255 else "u1") if maxval > 1 else (b"P2", None)
    header = kind + f"\n# a comment\n40 30\n{maxval}\n".encode()
    if sample is None:
        body = " ".join(map(str, value.ravel())).encode() + b"\n"
    else:
        body = value.astype(sample).tobytes()
    f = tmp_path / "m.pgm"
    f.write_bytes(header + body)
    blocked = read_source(f).occupied
    free_expected = value / maxval > 0.75 + 1e-9
    assert np.array_equal(~blocked, free_expected)


# --- data loss ----------------------------------------------------------------------------


@pytest.fixture()
def built(rooms):
    m = api.build_map(rooms / "rooms.png")
    m.save(rooms / "m.cdtmap")
    m.set_init((5, 17)).save(rooms / "m.cdtinit")
    return rooms


def _snapshot(d: Path) -> dict:
    return {
        p.relative_to(d): (p.read_bytes() if p.is_file() else None)
        for p in sorted(d.rglob("*"))
        if not p.is_symlink()
    }


@pytest.mark.parametrize(
    "args",
    [
        ("export", "{d}/m.cdtmap", "-o", "{d}/m.cdtmap"),
        ("export", "{d}/m.cdtmap", "-o", "{d}/hard.geojson"),
        ("export", "{d}/m.cdtmap", "-o", "{d}/m.txt"),
        ("set-init", "{d}/m.cdtmap", *START, "-o", "{d}/m.cdtmap"),
        ("set-init", "{d}/m.cdtmap", *START, "-o", "{d}/link.cdtinit"),
        ("build-map", "{d}/rooms.png", "-o", "{d}/rooms.png"),
        ("build-map", "{d}/m.cdtinit", "-o", "{d}/m.cdtinit"),
        ("render", "{d}/m.cdtmap", "-o", "{d}/hard.png"),
        ("distance-field", "{d}/m.cdtinit", "-o", "{d}/m.cdtinit"),
        ("distance-field", "{d}/m.cdtinit", "-o", "{d}/hard.npy"),
    ],
)
def test_an_output_is_never_one_of_the_inputs(built, args):
    os.link(built / "m.cdtmap", built / "hard.geojson")
    os.link(built / "m.cdtmap", built / "hard.png")
    os.link(built / "m.cdtinit", built / "hard.npy")
    os.symlink(built / "m.cdtmap", built / "link.cdtinit")
    before = _snapshot(built)
    code, out, err = run_cli(*(a.format(d=built) for a in args))
    one_error(code, err)
    assert _snapshot(built) == before


def test_an_output_that_is_a_device_is_refused(built):
    line = one_error(*run_cli("export", built / "m.cdtmap", "-o", "/dev/null")[::2])
    assert "/dev/null" in line


def _plan_entry(rooms: Path) -> Path:
    # two goals: the entry holds a SetInit too (one goal is searched point to point)
    assert plan(rooms, *START, *GOAL, "--goal", "30", "5")[0] == 0
    return next((rooms / "cache").glob("*/map.cdtmap")).parent


def test_cache_clear_never_follows_symlinks(rooms):
    entry = _plan_entry(rooms)
    outside = rooms / "precious"
    outside.mkdir()
    (outside / "map.cdtmap").write_bytes(b"keep me")
    (outside / "map.json").write_bytes(b"{}")
    os.symlink(outside, rooms / "cache" / ("f" * 32))  # an entry name pointing outside
    (entry / "map.json").unlink()
    os.symlink(outside / "map.json", entry / "map.json")  # a file of an entry pointing outside
    code, out, err = run_cli("cache", "clear", "--cache-dir", rooms / "cache")
    assert code == 0, err
    assert (outside / "map.cdtmap").read_bytes() == b"keep me"
    assert (outside / "map.json").read_bytes() == b"{}"
    assert (rooms / "cache" / ("f" * 32)).is_symlink()  # not ours: left alone


def test_cache_clear_only_empties_a_cache_folder(rooms):
    d = rooms / "not-a-cache"
    (d / ("a" * 32)).mkdir(parents=True)
    (d / ("a" * 32) / "map.cdtmap").write_bytes(b"someone's file")
    line = one_error(*run_cli("cache", "clear", "--cache-dir", d)[::2])
    assert "not a cdt cache folder" in line
    assert (d / ("a" * 32) / "map.cdtmap").read_bytes() == b"someone's file"


def test_cache_files_are_private(rooms):
    entry = _plan_entry(rooms)
    assert stat.S_IMODE(entry.stat().st_mode) & 0o077 == 0
    assert stat.S_IMODE((rooms / "cache").stat().st_mode) & 0o077 == 0
    files = list(entry.iterdir())
    assert len(files) == 4
    for f in files:
        assert stat.S_IMODE(f.stat().st_mode) & 0o177 == 0, f


@pytest.mark.parametrize(
    "args, src",
    [
        (("--start", "18", "15", *GOAL), "rooms.png"),  # start inside the box
        ((*START, *GOAL), "black.png"),  # no free space
        ((*START, *GOAL, "--inflate", "100"), "rooms.png"),  # the robot fits nowhere
    ],
)
def test_a_failed_plan_leaves_no_entry(rooms, args, src):
    cv2.imwrite(str(rooms / "black.png"), np.zeros((20, 20), np.uint8))
    one_error(*plan(rooms, *args, "-q", src=src)[::2])
    assert [p for p in (rooms / "cache").glob("*") if p.name != "CACHEDIR.TAG"] == []


def test_cache_size_cap_evicts_the_least_recently_used(rooms, monkeypatch):
    monkeypatch.delenv("CDT_CACHE_MAX", raising=False)
    for inflate in ("0", "0.5", "1"):
        assert plan(rooms, *START, *GOAL, "--inflate", inflate)[0] == 0
    cache = rooms / "cache"
    listing = json.loads(run_cli("cache", "list", "--cache-dir", cache, "--json")[1])["entries"]
    assert len(listing) == 3 and all(e["size_bytes"] > 0 for e in listing)
    assert all(0 <= e["last_used_seconds"] < 600 for e in listing)
    by_inflate = {e["options"]["inflate"]: cache / e["key"] for e in listing}
    old = time.time() - 10 * EVICT_GRACE_SECONDS
    for k, inflate in enumerate((0.5, 0.0, 1.0)):  # least recently used: inflate 0.5
        os.utime(by_inflate[inflate], (old + k, old + k))
    one = max(e["size_bytes"] for e in listing)
    # room for two entries: planning again on inflate 1 evicts only the oldest (0.5)
    code, _, err = plan(rooms, *START, *GOAL, "--inflate", "1", "--cache-max", str(2 * one + 10))
    assert code == 0 and "removed 1 least recently used" in err
    assert not by_inflate[0.5].exists() and by_inflate[0.0].exists() and by_inflate[1.0].exists()
    # the environment variable; the entry in use is kept even when the cap is below it
    monkeypatch.setenv("CDT_CACHE_MAX", "1k")
    assert plan(rooms, *START, *GOAL, "--inflate", "1")[0] == 0
    assert not by_inflate[0.0].exists() and by_inflate[1.0].exists()
    text = run_cli("cache", "list", "--cache-dir", cache)[1]
    assert "last used" in text and "kB" in text


def test_cache_cap_spares_entries_in_use(rooms):
    for inflate in ("0", "1"):
        assert plan(rooms, *START, *GOAL, "--inflate", inflate)[0] == 0
    code, _, err = plan(rooms, *START, *GOAL, "--cache-max", "1")
    assert code == 0 and len(list((rooms / "cache").glob("*/map.cdtmap"))) == 2  # both recent


def test_cache_max_parsing(rooms, monkeypatch):
    assert parse_size("2G", "x") == DEFAULT_MAX_BYTES == 2_000_000_000
    assert parse_size("1.5GiB", "x") == 1.5 * 2**30 and parse_size("500 MB", "x") == 5e8
    assert "--cache-max" in one_error(*plan(rooms, *START, *GOAL, "--cache-max", "lots")[::2])
    monkeypatch.setenv("CDT_CACHE_MAX", "-1")
    assert "CDT_CACHE_MAX" in one_error(*plan(rooms, *START, *GOAL)[::2])


# --- unbounded resources ------------------------------------------------------------------


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
@pytest.mark.parametrize(
    "args",
    [
        ("info", "/dev/zero"),
        ("set-init", "/dev/zero", *START, "-o", "{d}/x.cdtinit"),
        ("get-goal", "/dev/zero", *GOAL),
        ("get-goal", "{d}/m.cdtinit", "--goals", "/dev/zero"),
        ("render", "/dev/zero", "-o", "{d}/x.png"),
        ("build-map", "/dev/zero", "-o", "{d}/x.cdtmap"),
        ("plan", "/dev/zero", *START, *GOAL, "--cache-dir", "{d}/cache"),
    ],
)
def test_devices_are_refused_promptly_in_bounded_memory(built, args):
    t0 = time.perf_counter()
    r = run_limited([a.format(d=built) for a in args], mem_mb=1200, timeout=30)
    assert "regular file" in one_error(r.returncode, r.stderr)
    assert time.perf_counter() - t0 < 20


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_endless_stdin_goals_are_refused_at_the_first_long_line(built):
    with open("/dev/zero", "rb") as zero:
        r = run_limited(["get-goal", built / "m.cdtinit", "--goals", "-"], stdin=zero, timeout=30)
    assert "-:1: line longer than" in one_error(r.returncode, r.stderr)


def test_a_10_mb_goal_line_is_not_echoed(built):
    f = built / "goals.txt"
    f.write_text("35 35\n" + "1" * 10_000_000 + "\n")
    code, out, err = run_cli("get-goal", built / "m.cdtinit", "--goals", f)
    assert "goals.txt:2" in one_error(code, err.replace(out, "")) and len(err) < 500


def test_goals_from_a_pipe_are_read(built):
    fifo = built / "goals.fifo"
    os.mkfifo(fifo)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cdt_cli",
            "get-goal",
            built / "m.cdtinit",
            "--goals",
            fifo,
            "--format",
            "jsonl",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    with open(fifo, "w") as w:
        w.write("35 35\n")
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 0 and json.loads(out)["reachable"]


def test_a_2_gb_sparse_pgm_is_not_read_whole(tmp_path):
    f = tmp_path / "sparse.pgm"
    img = rooms_image()
    with open(f, "wb") as out:
        out.write(b"P5\n60 40\n255\n" + img.tobytes())
        out.truncate(2 << 30)  # a hole of zeros after the pixels
    r = run_limited(["build-map", f, "-o", tmp_path / "m.cdtmap", "-q"], mem_mb=1200)
    assert r.returncode == 0, r.stderr
    assert api.load_map(tmp_path / "m.cdtmap").meta["raster_shape"] == [40, 60]
    g = tmp_path / "sparse.png"
    with open(g, "wb") as out:
        ok, png = cv2.imencode(".png", img)
        out.write(png.tobytes())
        out.truncate(2 << 30)
    r = run_limited(["build-map", g, "-o", tmp_path / "n.cdtmap"], mem_mb=1200)
    assert "more than" in one_error(r.returncode, r.stderr)


def _tiff_with_late_directory(w: int, h: int, offset: int) -> bytes:
    """A classic TIFF whose only directory sits ``offset`` bytes in (RGBA, 16 bits)."""
    entries = [(256, 4, 1, w), (257, 4, 1, h), (258, 3, 1, 16), (277, 3, 1, 4)]
    ifd = struct.pack("<H", len(entries))
    ifd += b"".join(struct.pack("<HHII", *e) for e in entries) + b"\0\0\0\0"
    return b"II*\x00" + struct.pack("<I", offset) + b"\0" * (offset - 8) + ifd


def _jpeg_with_padding(w: int, h: int, segments: int) -> bytes:
    """A JPEG whose frame header follows ``segments`` comment segments of 60000 bytes and a run
    of fill bytes."""
    com = b"\xff\xfe" + struct.pack(">H", 60002) + b"x" * 60000
    sof = b"\xff\xc0" + struct.pack(">HBHH", 11, 8, h, w) + b"\x01\x01\x11\x00"
    return b"\xff\xd8" + com * segments + b"\xff" * 100_000 + sof


@pytest.mark.parametrize(
    "name, data",
    [
        ("late.tif", _tiff_with_late_directory(30000, 30000, 240_000)),
        ("padded.jpg", _jpeg_with_padding(40000, 40000, 30)),
    ],
    ids=["tiff", "jpeg"],
)
def test_image_size_is_found_wherever_the_header_puts_it(tmp_path, name, data):
    f = tmp_path / name
    f.write_bytes(data)
    r = run_limited(["build-map", f, "-o", tmp_path / "m.cdtmap"], mem_mb=1200)
    assert "max-pixels" in one_error(r.returncode, r.stderr)


def test_real_tiff_and_padded_jpeg_still_read(tmp_path):
    img = rooms_image()
    tif = tmp_path / "m.tif"
    cv2.imwrite(str(tif), np.repeat(img, 40, axis=0))  # > 64 KiB: libtiff puts the IFD last
    assert read_source(tif).occupied.shape == (1600, 60)
    with pytest.raises(CdtError, match="max-pixels"):
        read_source(tif, max_pixels=1000)
    ok, jpg = cv2.imencode(".jpg", np.repeat(img, 4, axis=1))
    jpg = jpg.tobytes()
    com = b"\xff\xfe" + struct.pack(">H", 60002) + b"c" * 60000
    (tmp_path / "p.jpg").write_bytes(jpg[:2] + com * 3 + jpg[2:])
    assert read_source(tmp_path / "p.jpg").occupied.shape == (40, 240)


# --- internal errors become one line, exit 2 ----------------------------------------------


def _ros(d: Path, image: str = "rooms.png", resolution="0.05", origin="[0, 0, 0]") -> Path:
    y = d / "r.yaml"
    y.write_text(
        f"image: {image}\nresolution: {resolution}\norigin: {origin}\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    return y


def _crafted_meta(d: Path, key: str, value) -> Path:
    doc = read_document(d / "m.cdtmap", format="cdtmap", max_version=cdtmap.VERSION)
    if key == "scale":
        doc.meta["frame"] = {**doc.meta["frame"], "scale": [value, value]}
    else:
        doc.meta[key] = value
    f = d / f"crafted-{key}.cdtmap"
    write_document(f, doc)
    return f


CASES = {
    "ros image of 5000 chars": lambda d: (
        "build-map",
        _ros(d, "a" * 5000 + ".png"),
        "-o",
        d / "o.cdtmap",
    ),
    "-o of 300 chars": lambda d: ("build-map", d / "rooms.png", "-o", d / ("a" * 300 + ".cdtmap")),
    "plan with -o-like long goals file": lambda d: (
        "get-goal",
        d / "m.cdtinit",
        "--goals",
        d / ("g" * 300),
    ),
    "resolution 1e200": lambda d: ("build-map", _ros(d, resolution="1e200"), "-o", d / "o.cdtmap"),
    "resolution 1e-200": lambda d: (
        "build-map",
        _ros(d, resolution="1e-200"),
        "-o",
        d / "o.cdtmap",
    ),
    "origin 1e300": lambda d: ("build-map", _ros(d, origin="[1e300, 0, 0]"), "-o", d / "o.cdtmap"),
    "resolution too fine for origin": lambda d: (
        "build-map",
        _ros(d, resolution="1e-9", origin="[1e6, 0, 0]"),
        "-o",
        d / "o.cdtmap",
    ),
    "pgm width of 5000 digits": lambda d: (
        "build-map",
        _write(d / "w.pgm", b"P5\n" + b"9" * 5000 + b" 10\n255\n"),
        "-o",
        d / "o.cdtmap",
    ),
    "geojson role list": lambda d: (
        "build-map",
        _write(d / "g.geojson", _collection(_polygon([SQUARE], ["boundary"])).encode()),
        "-o",
        d / "o.cdtmap",
    ),
    "goals file with 0xff": lambda d: (
        "get-goal",
        d / "m.cdtinit",
        "--goals",
        _write(d / "g.txt", b"35 35\n\xff 1\n"),
    ),
    "distance-field --scale 1000": lambda d: (
        "distance-field",
        d / "m.cdtinit",
        "-o",
        d / "x.png",
        "--scale",
        "1000",
    ),
    "distance-field --scale 1000 npy": lambda d: (
        "distance-field",
        d / "m.cdtinit",
        "-o",
        d / "x.npy",
        "--scale",
        "1000",
    ),
    "plan --inflate nan": lambda d: (
        "plan",
        d / "rooms.png",
        *START,
        *GOAL,
        "--cache-dir",
        d / "cache",
        "--inflate",
        "nan",
    ),
    "render --max-size 100000": lambda d: (
        "render",
        d / "m.cdtmap",
        "-o",
        d / "x.png",
        "--max-size",
        "100000",
    ),
    "frame scale 1e-320": lambda d: ("info", _crafted_meta(d, "scale", 1e-320)),
    "raster_shape 1e18": lambda d: (
        "render",
        _crafted_meta(d, "raster_shape", [10**18, 10**18]),
        "-o",
        d / "x.png",
    ),
    "raster_shape float": lambda d: (
        "render",
        _crafted_meta(d, "raster_shape", [1e18, 2.5]),
        "-o",
        d / "x.png",
    ),
}


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line_and_exit_2(built, case):
    args = CASES[case](built)
    before = {p for p in built.rglob("*")}
    code, out, err = run_cli(*args)
    assert len(one_error(code, err.replace(out, ""))) < 400
    new = {p for p in built.rglob("*")} - before
    assert not [p for p in new if p.suffix in (".cdtmap", ".cdtinit", ".png", ".npy")]


def test_a_huge_goal_is_outside_the_map_without_warnings(built):
    r = run_limited(["get-goal", built / "m.cdtinit", "--goal", "1e99", "1", "--goal", "35", "35"])
    assert r.returncode == 4 and "outside the map" in r.stderr
    assert "Warning" not in r.stderr and "Traceback" not in r.stderr
    assert "length" in r.stdout  # the good goal is still answered
    r = run_limited(["get-goal", built / "m.cdtinit", "--goal", "1e308", "1"])
    assert "outside any map" in one_error(r.returncode, r.stderr)
    (built / "g.txt").write_text("35 35\n-1e300 5\n")
    code, out, err = run_cli("get-goal", built / "m.cdtinit", "--goals", built / "g.txt")
    assert "g.txt:2" in one_error(code, err) and "outside any map" in err
    # a 4 x 2 map: 1e308 once overflowed the point location into a cell (an internal error)
    (built / "tiny.pgm").write_bytes(
        b"P5\n4 2\n100\n" + bytes([0, 50, 100, 100, 100, 100, 100, 100])
    )
    args = ("plan", built / "tiny.pgm", "--start", "1e308", "5", *GOAL, "--cache-dir", built / "c")
    assert "outside any map" in one_error(*run_cli(*args, "-q")[::2])


def test_negative_numbers_in_every_spelling_are_values(built):
    for y in ("-5e6", "-5E+6", "-.5", "-5."):
        code, out, err = run_cli("get-goal", built / "m.cdtinit", "--goal", "35", y)
        assert code == 4 and "outside the map" in err, err


def test_stdout_on_a_full_disk_or_closed(built):
    args = ["get-goal", built / "m.cdtinit", *GOAL]
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-m", "cdt_cli", *map(str, args)]
    with open("/dev/full", "w") as full:
        r = subprocess.run(cmd, stdout=full, stderr=subprocess.PIPE, text=True, env=env, timeout=60)
    assert "No space left" in one_error(r.returncode, r.stderr)
    r = subprocess.run(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        timeout=60,
        pass_fds=(),
        preexec_fn=lambda: os.close(1),
    )
    assert "standard output is closed" in one_error(r.returncode, r.stderr)


def test_internal_errors_exit_1_with_a_traceback_only_in_debug(built, monkeypatch):
    def bug(*a, **k):
        raise RuntimeError("a bug")

    monkeypatch.setattr(api.Init, "get_goals", bug)
    monkeypatch.delenv("CDT_DEBUG", raising=False)
    code, _, err = run_cli("get-goal", built / "m.cdtinit", *GOAL)
    assert code == 1 and err.startswith("cdt: internal error: RuntimeError: a bug")
    assert "Traceback" not in err and len(err.splitlines()) == 1
    with pytest.raises(RuntimeError, match="a bug"):
        run_cli("--debug", "get-goal", built / "m.cdtinit", *GOAL)
    monkeypatch.setenv("CDT_DEBUG", "1")
    with pytest.raises(RuntimeError, match="a bug"):
        run_cli("get-goal", built / "m.cdtinit", *GOAL)


# --- messages -----------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["json", "geojson"])
def test_a_bad_goal_line_in_a_document_format_keeps_the_goals_before_it(built, fmt):
    f = built / "goals.txt"
    f.write_text("35 35\n30 5\nnot a goal\n5 35\n")
    code, out, err = run_cli("get-goal", built / "m.cdtinit", "--goals", f, "--format", fmt)
    assert "goals.txt:3" in one_error(code, err)
    assert out.count('"goal"') == 2  # both goals before the bad line are answered
    with pytest.raises(json.JSONDecodeError):  # and the document is not closed as if complete
        json.loads(out)
    code, out, err = run_cli("get-goal", built / "m.cdtinit", "--goals", f, "--format", "jsonl")
    assert code == 2 and [json.loads(x)["goal"] for x in out.splitlines()] == [[35, 35], [30, 5]]


def test_plans_running_together_under_a_tiny_cap_all_succeed(rooms):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    base = [sys.executable, "-m", "cdt_cli", "plan", str(rooms / "rooms.png"), *START, *GOAL]
    base += ["--format", "jsonl", "--cache-dir", str(rooms / "cache"), "--cache-max", "1"]
    procs = [
        subprocess.Popen(
            [*base, "--inflate", r], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
        )
        for r in ("0", "0.5", "1", "0")
    ]
    results = [(p.communicate(timeout=120), p.returncode)[::-1] for p in procs]
    results = [(code, out, err) for code, (out, err) in results]
    assert all(code == 0 for code, _, _ in results), [err for _, _, err in results]
    assert results[0][1] == results[3][1]  # same question, same answer, whoever filled it
    want = api.build_map(rooms / "rooms.png", inflate=1).set_init((5, 17)).get_goal((35, 35))
    assert json.loads(results[2][1])["length"] == pytest.approx(want.length, rel=1e-12)
