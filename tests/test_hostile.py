"""Hostile input and the plan cache (issue 13): no silent wrong answer, no deleted file, no
unbounded read, no internal error. Each case is built in a temporary folder."""

from __future__ import annotations

import errno
import json
import os
import resource
import signal
import stat
import struct
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import CDT, error_line, run_cli
from rooms_map import rooms_image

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

    env = {k: v for k, v in os.environ.items() if k != "CDT_DEBUG"}
    return subprocess.run(
        [*CDT, *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        preexec_fn=limit,
        stdin=stdin,
        timeout=timeout,
        **kw,
    )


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
    cmd = [*CDT, "get-goal", built / "m.cdtinit", "--goals", fifo, "--format", "jsonl"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    try:
        # Opened without blocking, so a reader that never comes (cdt failed before opening
        # the pipe) fails the test instead of hanging it.
        deadline = time.monotonic() + 60
        while True:
            try:
                w = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
                break
            except OSError as e:
                if e.errno != errno.ENXIO or p.poll() is not None or time.monotonic() > deadline:
                    raise AssertionError(f"cdt never opened the pipe (exit {p.poll()})") from e
                time.sleep(0.01)
        os.write(w, b"35 35\n")
        os.close(w)
        out, _ = p.communicate(timeout=60)
    finally:
        p.kill()
        p.wait()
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
    cmd = [*CDT, *map(str, args)]
    with open("/dev/full", "w") as full:
        r = subprocess.run(cmd, stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
    assert "No space left" in one_error(r.returncode, r.stderr)
    r = subprocess.run(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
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
    base = [*CDT, "plan", str(rooms / "rooms.png"), *START, *GOAL]
    base += ["--format", "jsonl", "--cache-dir", str(rooms / "cache"), "--cache-max", "1"]
    procs = [
        subprocess.Popen([*base, "--inflate", r], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for r in ("0", "0.5", "1", "0")
    ]
    results = [(p.communicate(timeout=120), p.returncode)[::-1] for p in procs]
    results = [(code, out, err) for code, (out, err) in results]
    assert all(code == 0 for code, _, _ in results), [err for _, _, err in results]
    assert results[0][1] == results[3][1]  # same question, same answer, whoever filled it
    want = api.build_map(rooms / "rooms.png", inflate=1).set_init((5, 17)).get_goal((35, 35))
    assert json.loads(results[2][1])["length"] == pytest.approx(want.length, rel=1e-12)


# --- round 3 (issue 21): no hang, no planted answer, no overwritten input, no exit 1 -------


def _crafted_init(d: Path, name: str, change) -> Path:
    """``m.cdtinit`` with ``change(arrays)`` applied and its digests recomputed (as an attacker
    who knows the format would write it)."""
    doc = read_document(d / "m.cdtinit", format="cdtinit", max_version=9)
    doc.arrays = {k: v.copy() for k, v in doc.arrays.items()}
    change(doc.arrays)
    write_document(d / name, doc)
    return d / name


def _reached(a: dict) -> np.ndarray:
    """Corners with a parent, nearest first."""
    linked = np.flatnonzero(a["parent"] >= 0)
    return linked[np.argsort(a["g"][linked])]


def _cycle(a: dict) -> None:
    """Two reached corners made each other's parent, at one distance (so only the cycle
    check, not the distance check, can see it)."""
    i, j = _reached(a)[:2]
    a["parent"][i], a["parent"][j] = j, i
    a["g"][j] = a["g"][i]


def _nearer_than_parent(a: dict) -> None:
    i = _reached(a)[-1]
    a["g"][i] = a["g"][a["parent"][i]] / 2


def _source_with_parent(a: dict) -> None:
    a["parent"][-1] = _reached(a)[0]


@pytest.mark.parametrize(
    "change, words",
    [
        (_cycle, "cycle"),
        (_nearer_than_parent, "nearer than its parent"),
        (_source_with_parent, "source has a parent"),
    ],
)
@pytest.mark.parametrize("command", ["get-goal", "render", "distance-field"])
def test_a_crafted_shortest_path_tree_is_refused_at_load(built, change, words, command):
    init = _crafted_init(built, "crafted.cdtinit", change)
    args = {
        "get-goal": ["get-goal", init, "--goal", "35", "35"],
        "render": ["render", built / "m.cdtmap", "--init", init, *GOAL, "-o", built / "r.png"],
        "distance-field": ["distance-field", init, "-o", built / "f.npy"],
    }[command]
    r = run_limited(args, timeout=30)  # before the fix the cycle spun here forever
    line = one_error(r.returncode, r.stderr)
    assert "corrupt init file" in line and words in line


def test_the_compiled_walk_up_the_tree_is_bounded():
    from cdt_cli.planning._getgoal import trace

    row = np.full(7, 100.0)  # an interval J far away: the goal is reached straight
    parent = np.array([1, 0, -1], np.int32)
    with pytest.raises(CdtError, match="cycle"):
        trace(np.zeros((3, 2)), parent, 0, row, 9, 9, 9, 9, set())
    xy = np.arange(6.0).reshape(3, 2)
    path = trace(xy, np.array([2, 0, -1], np.int32), 1, row, 9, 9, 9, 9, set())
    assert path.tolist() == [[4, 5], [0, 1], [2, 3], [9, 9]]


_INTERRUPTED = """
import sys, numpy as np
from cdt_cli import api
init = api.load_init(sys.argv[1])
init.planner
if sys.argv[2] in ("pairs", "paths"):
    m = init.map
    pts = np.random.default_rng(0).uniform(0, 40, (4_000_000, 2))
    m.lengths(pts[:10], pts[10:20])  # the search's workspace, before the clock starts
print("ready", flush=True)
try:
    if sys.argv[2] == "goals":
        init.distances(np.random.default_rng(0).uniform(0, 40, (10_000_000, 2)))
    elif sys.argv[2] in ("pairs", "paths"):
        run = m.lengths if sys.argv[2] == "pairs" else m.paths
        run(pts[: len(pts) // 2], pts[len(pts) // 2 :])
    else:
        init.distance_field(scale=300)
except KeyboardInterrupt:
    sys.exit(130)
"""


#: how an interrupted cdt ends: exit 130 from its handler, or killed by the signal itself when
#: it lands before the handler is set (a loaded machine can spend over a second starting
#: Python); a shell shows both as 130
INTERRUPTED = (130, -signal.SIGINT)


def _interrupt(cmd: list, *, wait_line: bool, after: float = 1.0) -> tuple[int, float]:
    """(exit code, seconds from SIGINT to exit) of ``cmd`` interrupted ``after`` seconds in."""

    env = dict(os.environ)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        if wait_line:
            assert p.stdout.readline().strip() == "ready"
        time.sleep(after)
        assert p.poll() is None, "finished before the interrupt: make the work longer"
        t = time.monotonic()
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=30)
        return p.returncode, time.monotonic() - t
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


@pytest.mark.parametrize("work", ["goals", "field", "pairs", "paths"])
def test_ctrl_c_stops_the_compiled_loops_within_a_second(built, work):
    code, took = _interrupt(
        [sys.executable, "-c", _INTERRUPTED, str(built / "m.cdtinit"), work], wait_line=True
    )
    assert code == 130 and took < 1.0


def test_ctrl_c_stops_get_goal_on_a_long_batch_with_exit_130(built):
    goals = np.random.default_rng(1).uniform(0, 40, (300_000, 2))
    np.savetxt(built / "goals.txt", goals, fmt="%.4f")
    cmd = [*CDT, "get-goal", str(built / "m.cdtinit")]
    code, took = _interrupt([*cmd, "--goals", str(built / "goals.txt"), "-q"], wait_line=False)
    assert code in INTERRUPTED and took < 2.0


def test_ctrl_c_or_refusal_on_a_crafted_init_within_2_s(built):
    """The cycle that used to spin forever: refused at load, so the run is over (exit 2)
    before an interrupt could be needed; an interrupt that lands first still exits 130."""
    init = _crafted_init(built, "crafted.cdtinit", _cycle)
    cmd = [*CDT, "get-goal", str(init), "--goal", "35", "35"]
    env = dict(os.environ)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        time.sleep(1.0)
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
        p.communicate(timeout=2)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode in (2, *INTERRUPTED)


def _plant(entry: Path) -> Path:
    """Every candidate distance of the entry's init +1000, digests recomputed: the answer an
    attacker would plant. The planted file replaces the entry's (same name)."""
    f = next(entry.glob("init-*.cdtinit"))
    doc = read_document(f, format="cdtinit", max_version=9)
    doc.arrays = {**doc.arrays, "cand_table": doc.arrays["cand_table"].copy()}
    doc.arrays["cand_table"][:, 2] += 1000
    write_document(f, doc)
    return f


def _plan_lengths(rooms: Path) -> tuple[list, str]:
    code, out, err = plan(rooms, *START, *GOAL, "--format", "jsonl")
    assert code == 0, err
    return lengths(out), err


def test_an_entry_file_writable_by_others_is_not_read(rooms):
    entry = _plan_entry(rooms)
    truth = expected_lengths(rooms / "rooms.png", (5, 17), [(35, 35)])
    planted = _plant(entry)
    planted.chmod(0o666)
    got, err = _plan_lengths(rooms)
    assert got == truth and "not written by this user" in err
    assert stat.S_IMODE(planted.stat().st_mode) == 0o600  # rebuilt, private again


def test_the_cache_folder_and_new_parents_are_made_private(rooms):
    root = rooms / "a" / "b" / "cache"
    code, _, err = run_cli("plan", rooms / "rooms.png", *START, *GOAL, "--cache-dir", root)
    assert code == 0, err
    for folder in (rooms / "a", rooms / "a" / "b", root):
        assert stat.S_IMODE(folder.stat().st_mode) == 0o700, folder
    root.chmod(0o777)  # left open (umask 000): tightened on the next read
    assert run_cli("plan", rooms / "rooms.png", *START, *GOAL, "--cache-dir", root)[0] == 0
    assert stat.S_IMODE(root.stat().st_mode) == 0o700


ROOT_ONLY = pytest.mark.skipif(
    not hasattr(os, "geteuid") or os.geteuid() != 0,
    reason="files owned by another user can only be made by root",
)
OTHER_UID = 65534  # nobody


@ROOT_ONLY
@pytest.mark.parametrize("owned", ["init file", "entry folder", "cache folder"])
def test_an_entry_planted_by_another_user_is_not_used(rooms, owned):
    """Another user plants the victim's own entry (every distance +1000, digests recomputed)
    in a cache folder they created or that was left open: the answer is still the true one."""
    entry = _plan_entry(rooms)
    truth = expected_lengths(rooms / "rooms.png", (5, 17), [(35, 35)])
    planted = _plant(entry)
    target = {"init file": planted, "entry folder": entry, "cache folder": rooms / "cache"}
    os.chown(target[owned], OTHER_UID, OTHER_UID)
    before = planted.read_bytes()
    got, err = _plan_lengths(rooms)
    assert got == truth
    said = [line for line in err.splitlines() if "another user" in line or "this user" in line]
    assert len(said) == 1, err
    if owned != "init file":  # not ours to replace: left as it was, used by no one
        assert planted.read_bytes() == before
        assert not list(Path(os.environ.get("TMPDIR", "/tmp")).glob("cdt-plan-*/" + entry.name))


@pytest.mark.parametrize(
    "origin, resolution", [((1e20, 0), 1), ((0, 0), 1e-200), ((0, 1e200), 1), ((5, 5), 1e101)]
)
def test_an_array_frame_is_refused_as_the_yaml_reader_refuses_it(tmp_path, origin, resolution):
    cv2.imwrite(str(tmp_path / "rooms.png"), rooms_image())
    y = _ros(tmp_path, resolution=repr(resolution), origin=f"[{origin[0]!r}, {origin[1]!r}, 0]")
    with pytest.raises(CdtError) as from_yaml:
        api.build_map(y)
    with pytest.raises(CdtError) as from_array:
        api.build_map(rooms_image(), frame={"origin": origin, "resolution": resolution})
    assert str(from_yaml.value).endswith(f": {from_array.value}")


# --- no input overwritten, no half-written pair -------------------------------------------


def _field_cases(d: Path) -> dict:
    (d / "D.npy.json").write_bytes((d / "m.cdtmap").read_bytes())  # a map named as a sidecar
    return {
        "sidecar over --map": [
            "distance-field",
            d / "m.cdtinit",
            "--map",
            d / "D.npy.json",
            "-o",
            d / "D.npy",
        ],
        "field over the map's image": ["distance-field", d / "m.cdtinit", "-o", d / "rooms.png"],
        "render over the map's image": ["render", d / "m.cdtmap", "-o", d / "rooms.png"],
        "render with init over the image": [
            "render",
            d / "m.cdtmap",
            "--init",
            d / "m.cdtinit",
            "-o",
            d / "rooms.png",
        ],
    }


@pytest.mark.parametrize(
    "case",
    [
        "sidecar over --map",
        "field over the map's image",
        "render over the map's image",
        "render with init over the image",
    ],
)
def test_no_output_replaces_a_file_behind_the_inputs(built, monkeypatch, case):
    monkeypatch.chdir(built)  # the map records its image as given, relative to here
    args = _field_cases(built)[case]
    before = _snapshot(built)
    line = one_error(*run_cli(*args)[::2])
    assert "not overwriting it" in line
    assert _snapshot(built) == before


def test_export_never_replaces_the_geojson_a_map_was_built_from(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("g.geojson").write_text(_collection(_polygon([SQUARE], "boundary")))
    api.build_map("g.geojson").save("g.cdtmap")
    before = Path("g.geojson").read_bytes()
    line = one_error(*run_cli("export", "g.cdtmap", "-o", "g.geojson")[::2])
    assert "not overwriting it" in line and Path("g.geojson").read_bytes() == before


@pytest.mark.parametrize("extra", range(233, 238))
def test_an_output_whose_sidecar_name_is_too_long_is_refused_first(built, extra):
    out = built / ("a" * (extra - len(".npy")) + ".npy")
    assert len(out.name) == extra
    line = one_error(*run_cli("distance-field", built / "m.cdtinit", "-o", out)[::2])
    assert "file name longer" in line
    assert not list(built.glob("a*")) and not list(built.glob(".a*"))


def _failing(monkeypatch, which: str) -> None:
    """Make the sidecar's temp write (full disk) or its rename fail."""
    from cdt_cli.io import container

    if which == "write":
        real_write = container._write_temp

        def write(path, chunks, mode):
            if path.name.endswith(".json"):
                raise CdtError(f"cannot write {path}: No space left on device")
            return real_write(path, chunks, mode)

        monkeypatch.setattr(container, "_write_temp", write)
    else:
        real_rename = container._rename

        def rename(tmp, path):
            if path.name.endswith(".json"):
                tmp.unlink()
                raise CdtError(f"cannot write {path}: No space left on device")
            return real_rename(tmp, path)

        monkeypatch.setattr(container, "_rename", rename)


@pytest.mark.parametrize("which", ["write", "rename"])
def test_a_field_and_its_sidecar_are_written_as_one_unit(built, monkeypatch, which):
    out = built / "D.npy"
    assert run_cli("distance-field", built / "m.cdtinit", "-o", out)[0] == 0
    old = out.read_bytes()
    _failing(monkeypatch, which)
    code, _, err = run_cli("distance-field", built / "m.cdtinit", "-o", out, "--scale", "2")
    assert "No space left" in one_error(code, err)
    side = built / "D.npy.json"
    if which == "write":  # nothing renamed yet: the previous pair is whole
        assert out.read_bytes() == old and side.exists()
    else:  # the new array landed: the previous run's sidecar must not stay beside it
        assert np.load(out).shape == (80, 120) and not side.exists()
    assert not list(built.glob(".*.tmp"))


# --- Dask for real, and bounded parallelism -----------------------------------------------


def test_a_map_and_an_init_pickle_and_answer_the_same(built):
    import pickle

    m = api.load_map(built / "m.cdtmap")
    init = m.set_init((5, 17))
    goals = [(35, 35), (30, 5), (55, 20)]
    m.path((5, 17), goals[0])  # a map that has run the search (a compiled workspace) pickles too
    m2, init2 = pickle.loads(pickle.dumps((m, init)))
    assert m2.path((5, 17), goals[1]).to_json() == m.path((5, 17), goals[1]).to_json()
    assert [r.to_json() for r in init2.get_goals(goals)] == [
        r.to_json() for r in init.get_goals(goals)
    ]
    assert [r.to_json() for r in m2.set_init((5, 17)).get_goals(goals)] == [
        r.to_json() for r in init.get_goals(goals)
    ]


def _pairs_file(d: Path) -> Path:
    rng = np.random.default_rng(5)
    m = api.load_map(d / "m.cdtmap")
    pts = rng.uniform(0, 40, (60, 2))
    pts = pts[m.locate(pts) >= 0]
    lines = [
        f"{a!r},{b!r},{c!r},{e!r}"
        for (a, b), (c, e) in zip(pts[:6].tolist() * 3, pts[6:24].tolist(), strict=True)
    ]
    (d / "p.txt").write_text("\n".join(lines) + "\n")
    return d / "p.txt"


def test_pairs_on_a_process_cluster_equal_the_serial_answer(built):
    distributed = pytest.importorskip("distributed")
    pairs = _pairs_file(built)
    code, serial, err = run_cli("pairs", built / "m.cdtmap", "--pairs", pairs, "--jobs", "1")
    assert code == 0, err
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        host="127.0.0.1",
    ) as cluster:
        code, out, err = run_cli(
            "pairs", built / "m.cdtmap", "--pairs", pairs, "--scheduler", cluster.scheduler_address
        )
    assert code == 0, err
    assert out == serial


def _dask(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=dict(os.environ),
    )


def _stop(*procs: subprocess.Popen) -> None:
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _scheduler_address(scheduler_file: Path, proc: subprocess.Popen) -> str:
    for _ in range(300):  # at most 30 s
        if scheduler_file.exists():
            try:
                return json.loads(scheduler_file.read_text())["address"]
            except (ValueError, KeyError):
                pass
        assert proc.poll() is None, "the scheduler exited"
        time.sleep(0.1)
    raise AssertionError("the scheduler did not start within 30 s")


@pytest.fixture()
def scheduler(tmp_path):
    """A ``dask scheduler`` on 127.0.0.1 (its own process), stopped afterwards."""
    pytest.importorskip("distributed")
    f = tmp_path / "scheduler.json"
    proc = _dask(
        "scheduler",
        "--host",
        "127.0.0.1",
        "--port",
        "0",
        "--no-dashboard",
        "--scheduler-file",
        str(f),
        cwd=tmp_path,
    )
    try:
        yield _scheduler_address(f, proc), f, tmp_path
    finally:
        _stop(proc)


def test_pairs_on_a_scheduler_and_worker_in_their_own_processes(built, scheduler):
    address, f, folder = scheduler
    worker = _dask(
        "worker",
        "--scheduler-file",
        str(f),
        "--nworkers",
        "1",
        "--nthreads",
        "1",
        "--host",
        "127.0.0.1",
        "--no-dashboard",
        cwd=folder,
    )
    try:
        pairs = _pairs_file(built)
        code, serial, err = run_cli("pairs", built / "m.cdtmap", "--pairs", pairs, "--jobs", "1")
        assert code == 0, err
        r = run_limited(
            ["pairs", built / "m.cdtmap", "--pairs", pairs, "--scheduler", address],
            mem_mb=4000,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        assert r.stdout == serial
    finally:
        _stop(worker)


def test_a_scheduler_without_workers_times_out_with_exit_2(built, scheduler, monkeypatch):
    address = scheduler[0]
    monkeypatch.setenv("CDT_SCHEDULER_TIMEOUT", "2")
    t = time.monotonic()
    code, _, err = run_cli(
        "pairs", built / "m.cdtmap", "--pairs", _pairs_file(built), "--scheduler", address
    )
    assert "has no workers" in one_error(code, err) and time.monotonic() - t < 30


@pytest.fixture()
def garbage_server():
    """A 127.0.0.1 server answering every connection with garbage, for at most 60 s."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    srv.settimeout(0.2)
    done = threading.Event()

    def serve() -> None:
        end = time.monotonic() + 60
        while not done.is_set() and time.monotonic() < end:
            try:
                conn, _ = srv.accept()
            except OSError:
                continue
            with conn:
                conn.sendall(struct.pack("<Q", 2**63) + b"\xff" * 200)

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        done.set()
        t.join(5)
        srv.close()


def test_a_server_answering_garbage_is_exit_2(built, garbage_server, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setenv("CDT_SCHEDULER_TIMEOUT", "3")
    code, _, err = run_cli(
        "pairs", built / "m.cdtmap", "--pairs", _pairs_file(built), "--scheduler", garbage_server
    )
    assert "Dask scheduler" in one_error(code, err)


@pytest.mark.parametrize(
    "address", ["ucx://127.0.0.1:1", "tls://127.0.0.1:1", "ws://x:1", "tcp://h:"]
)
def test_a_scheduler_address_other_than_tcp_is_exit_2(built, address):
    code, _, err = run_cli(
        "pairs", built / "m.cdtmap", "--pairs", _pairs_file(built), "--scheduler", address
    )
    assert "only plain TCP" in one_error(code, err)


def test_jobs_are_capped_at_the_cores(built, monkeypatch):
    from concurrent import futures

    from cdt_cli.planning import pairs as pairs_module

    seen = []
    real = futures.ProcessPoolExecutor

    def pool(max_workers=None, **kw):
        seen.append(max_workers)
        return real(max_workers=max_workers, **kw)

    monkeypatch.setattr(futures, "ProcessPoolExecutor", pool)
    m = api.load_map(built / "m.cdtmap")
    rng = np.random.default_rng(2)
    pts = rng.uniform(0, 40, (400, 2))
    pts = pts[m.locate(pts) >= 0][:200]
    m.pairs(pts[:100], pts[100:200], jobs=300)
    assert seen and max(seen) <= pairs_module.default_jobs()


# --- no exit 1 from any input: each attack is exit 2 with one line -------------------------


def _resigned_map(d: Path, factor: float) -> Path:
    """``m.cdtmap`` with every corner times ``factor``, re-signed (digests recomputed)."""
    doc = read_document(d / "m.cdtmap", format="cdtmap", max_version=cdtmap.VERSION)
    doc.arrays = {**doc.arrays, "corners": doc.arrays["corners"] * factor}
    write_document(d / "huge.cdtmap", doc)
    return d / "huge.cdtmap"


def _scen(d: Path, line: str) -> Path:
    return _write(d / "s.scen", f"version 1\n{line}\n".encode())


DIGITS_309 = "9" * 309


def _yaml_case(key: str, value: str):
    """build-map of a ROS YAML whose ``key`` is written ``value``."""
    return lambda d: ("build-map", _ros(d, **{key: value}), "-o", d / "o.cdtmap")


ROUND3 = {
    "--cache-max of 309 digits": lambda d: (
        "plan",
        d / "rooms.png",
        *START,
        *GOAL,
        "--cache-dir",
        d / "cache",
        "--cache-max",
        DIGITS_309,
    ),
    "--cache-max 1e400 style": lambda d: (
        "plan",
        d / "rooms.png",
        *START,
        *GOAL,
        "--cache-dir",
        d / "cache",
        "--cache-max",
        "1" + "0" * 400,
    ),
    "--cache-max in Arabic-Indic digits": lambda d: (
        "plan",
        d / "rooms.png",
        *START,
        *GOAL,
        "--cache-dir",
        d / "cache",
        "--cache-max",
        "\u0661\u0660G",
    ),
    **{
        f"yaml {key} {value[:10]}": _yaml_case(key, value)
        for key, value in [
            ("resolution", "1" * 5001),
            ("resolution", "0x10"),
            ("resolution", "1:30"),
            ("resolution", "1_0"),
            ("origin", "[0o17, 0, 0]"),
        ]
    },
    "re-signed map, corners x 1e305, distance-field": lambda d: (
        "distance-field",
        d / "m.cdtinit",
        "--map",
        _resigned_map(d, 1e305),
        "-o",
        d / "f.npy",
    ),
    "re-signed map, corners x 1e305, render": lambda d: (
        "render",
        _resigned_map(d, 1e305),
        "-o",
        d / "r.png",
    ),
    "re-signed map, corners x 1e305, set-init": lambda d: (
        "set-init",
        _resigned_map(d, 1e305),
        "--start",
        "5",
        "17",
        "-o",
        d / "i.cdtinit",
    ),
    "goal 1_0": lambda d: ("get-goal", d / "m.cdtinit", "--goal", "1_0", "5"),
    "goal in Arabic-Indic digits": lambda d: (
        "get-goal",
        d / "m.cdtinit",
        "--goal",
        "\u0661\u0660",
        "5",
    ),
    "goal of 309 digits": lambda d: ("get-goal", d / "m.cdtinit", "--goal", DIGITS_309, "5"),
    "goals file 1_0": lambda d: (
        "get-goal",
        d / "m.cdtinit",
        "--goals",
        _write(d / "g.txt", b"35 35\n1_0 5\n"),
    ),
    "goals file Arabic-Indic": lambda d: (
        "get-goal",
        d / "m.cdtinit",
        "--goals",
        _write(d / "g.txt", "35 35\n\u0661\u0660 5\n".encode()),
    ),
    "pairs file 1_0": lambda d: (
        "pairs",
        d / "m.cdtmap",
        "--pairs",
        _write(d / "p.txt", b"5 17 35 35\n5 17 1_0 5\n"),
    ),
    "scen 1_0": lambda d: (
        "pairs",
        d / "m.cdtmap",
        "--scen",
        _scen(d, "0\tm.map\t60\t40\t5\t17\t1_0\t5\t1"),
    ),
    "--scale 1_0": lambda d: (
        "distance-field",
        d / "m.cdtinit",
        "-o",
        d / "f.npy",
        "--scale",
        "1_0",
    ),
    "--max-size in full-width digits": lambda d: (
        "render",
        d / "m.cdtmap",
        "-o",
        d / "r.png",
        "--max-size",
        "\uff11\uff10\uff10",
    ),
    "--jobs 1_0": lambda d: (
        "pairs",
        d / "m.cdtmap",
        "--pairs",
        _write(d / "p.txt", b"5 17 35 35\n"),
        "--jobs",
        "1_0",
    ),
    "--scheduler ucx://": lambda d: (
        "pairs",
        d / "m.cdtmap",
        "--pairs",
        _write(d / "p.txt", b"5 17 35 35\n"),
        "--scheduler",
        "ucx://127.0.0.1:1",
    ),
    "--scheduler tls://": lambda d: (
        "pairs",
        d / "m.cdtmap",
        "--pairs",
        _write(d / "p.txt", b"5 17 35 35\n"),
        "--scheduler",
        "tls://127.0.0.1:1",
    ),
    "distance-field --scale 199 as a heatmap": lambda d: (
        "distance-field",
        d / "m.cdtinit",
        "-o",
        d / "f.png",
        "--scale",
        "199",
    ),
    "distance-field --scale 400": lambda d: (
        "distance-field",
        d / "m.cdtinit",
        "-o",
        d / "f.npy",
        "--scale",
        "400",
    ),
    "render --distance --max-size 20000": lambda d: (
        "render",
        d / "m.cdtmap",
        "--init",
        d / "m.cdtinit",
        "--distance",
        "--max-size",
        "20000",
        "-o",
        d / "r.png",
    ),
}


@pytest.mark.parametrize("case", [*CASES, *ROUND3])
def test_bad_input_is_one_line_and_exit_2(built, case, monkeypatch):
    """Issue 13's bad inputs and round 3's (issue 21): exit 2, one line, no output file."""
    monkeypatch.setenv("CDT_SCHEDULER_TIMEOUT", "2")
    args = {**CASES, **ROUND3}[case](built)
    before = {p for p in built.rglob("*")}
    code, out, err = run_cli(*args)
    assert len(one_error(code, err.replace(out, ""))) < 400
    new = {p for p in built.rglob("*")} - before
    assert not [p for p in new if p.suffix in (".cdtmap", ".cdtinit", ".png", ".npy")]


@pytest.mark.parametrize("value", [DIGITS_309, "1_0", "\u0661\u0660", "1e999G"])
def test_cdt_cache_max_from_the_environment_is_read_strictly(rooms, monkeypatch, value):
    monkeypatch.setenv("CDT_CACHE_MAX", value)
    line = one_error(*plan(rooms, *START, *GOAL)[::2])
    assert "CDT_CACHE_MAX" in line


@pytest.mark.parametrize(
    "text, value", [("0.05", 0.05), ("5e-2", 0.05), ("+0.5", 0.5), ("'0.25'", 0.25), ("2", 2.0)]
)
def test_yaml_numbers_map_server_reads_still_read(tmp_path, text, value):
    from cdt_cli.io.readers.ros_yaml import parse_map_yaml

    doc = f"image: a.png\nresolution: {text}\norigin: [-1, {text}, 0]\nnegate: 0\n"
    doc += "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    none = {"occupied_thresh": None, "free_thresh": None, "negate": None}
    cfg = parse_map_yaml(doc.encode(), none)
    assert cfg["resolution"] == value and cfg["origin"] == (-1.0, value)
    assert cfg["negate"] is False and cfg["free_thresh"] == 0.196


def test_a_hash_in_a_scen_map_name_is_part_of_the_name(built):
    line = "0\tmaps/room#2.map\t60\t40\t5\t17\t35\t35\t1"
    code, out, err = run_cli("pairs", built / "m.cdtmap", "--scen", _scen(built, line))
    assert code in (0, 3, 4), err
    assert len(_rows_jsonl(out)) == 1


def _rows_jsonl(out: str) -> list:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def test_a_truncated_pgm_is_one_line_without_opencv_log(tmp_path):
    pgm = _write(tmp_path / "t.pgm", b"P5\n60 40\n255\n" + b"\xff" * 100)
    r = run_limited(["build-map", pgm, "-o", tmp_path / "t.cdtmap"])
    line = one_error(r.returncode, r.stderr)
    assert "truncated" in line and "[ERROR" not in r.stderr and "loadsave" not in r.stderr


def test_a_geojson_sliver_1e100_by_1e_100_never_exits_1(tmp_path):
    ring = [[0, 0], [1e100, 0], [1e100, 1e-100], [0, 1e-100], [0, 0]]
    g = _write(tmp_path / "g.geojson", _collection(_polygon([ring], "boundary")).encode())
    r = run_limited(["build-map", g, "-o", tmp_path / "g.cdtmap"], timeout=60)
    assert r.returncode in (0, 2), r.stderr
    if r.returncode == 2:
        one_error(r.returncode, r.stderr)
    else:
        m = api.load_map(tmp_path / "g.cdtmap")
        assert m.topology.n_cells == 1


def test_render_far_outside_the_map_is_answered_without_exact_tests(built):
    """Every pixel of a 1e100-wide window but one is far off the map: no cell holds it, and
    the point location says so from its grid alone (it used to test the border cells in the
    exact fallback, 138 s). The picture equals the window's own answer: outside everywhere."""
    m = api.load_map(built / "m.cdtmap")
    pts = np.array([[1e100, 1e100], [-1e100, 5.0], [5.0, 1e99], [1e50, -1e50]])
    assert (m.locate(pts) == -1).all()
    init = api.load_init(built / "m.cdtinit")
    assert all(r.length is None or not np.isfinite(r.length) for r in init.get_goals(pts))
    code, _, err = run_cli(
        "render",
        built / "m.cdtmap",
        "--init",
        built / "m.cdtinit",
        "--distance",
        "--window",
        "0",
        "0",
        "1e100",
        "1e100",
        "-o",
        built / "w.png",
    )
    assert code == 0, err
