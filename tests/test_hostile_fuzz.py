"""Fuzz over command lines with hostile files and values (issue 13): every run exits 0, 2, 3 or 4,
never 1, shows no traceback, stays in bounded memory, and touches no file but its output.

Each example runs ``cdt`` in a subprocess under an address-space limit, from a fresh output
folder, against a pool of valid and hostile input files that must come out byte-identical.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdt_cli import api
from cdt_cli.io import cdtmap
from cdt_cli.io.container import read_document, write_document

REPO = Path(__file__).resolve().parents[1]
MEMORY_LIMIT = 2 << 30  # bytes of address space per run (a normal run needs about 1 GB)
ALLOWED_EXITS = {0, 2, 3, 4}


def _write(path: Path, data: bytes) -> str:
    path.write_bytes(data)
    return str(path)


@pytest.fixture(scope="module")
def pool(tmp_path_factory) -> dict[str, list[str]]:
    """Input files by role: a valid one of each kind first, then hostile ones."""
    d = tmp_path_factory.mktemp("pool")
    img = np.full((40, 60), 255, np.uint8)
    img[:, 40:42] = 0
    img[10:25, 15:22] = 0
    cv2.imwrite(str(d / "rooms.png"), img)
    m = api.build_map(d / "rooms.png")
    m.save(d / "m.cdtmap")
    m.set_init((5, 17)).save(d / "m.cdtinit")
    yaml = "image: rooms.png\nresolution: {r}\norigin: {o}\nnegate: 0\n"
    yaml += "occupied_thresh: 0.65\nfree_thresh: 0.2\n"
    square = [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]
    feature = {"type": "Feature", "properties": {"role": "boundary"}}

    def geojson(rings, role="boundary") -> bytes:
        f = {**feature, "properties": {"role": role} if role else {}}
        f["geometry"] = {"type": "Polygon", "coordinates": rings}
        return json.dumps({"type": "FeatureCollection", "features": [f]}).encode()

    map_bytes = (d / "m.cdtmap").read_bytes()
    png = (d / "rooms.png").read_bytes()
    huge_png = b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR"
    huge_png += struct.pack(">IIBBBBB", 40000, 40000, 8, 0, 0, 0, 0) + b"\0" * 4
    (d / "folder").mkdir()
    sources = [
        str(d / "rooms.png"),
        _write(d / "r.yaml", yaml.format(r="0.05", o="[0, 0, 0]").encode()),
        _write(d / "g.geojson", geojson([square])),
        _write(d / "grid.map", b"type octile\nheight 3\nwidth 4\nmap\n..@.\n....\n.@..\n"),
        _write(d / "res.yaml", yaml.format(r="1e250", o="[0, 0, 0]").encode()),
        _write(d / "origin.yaml", yaml.format(r="0.05", o="[1e300, -1e300, 0]").encode()),
        _write(
            d / "longimg.yaml",
            yaml.replace("rooms.png", "a" * 5000).format(r="1", o="[0,0]").encode(),
        ),
        _write(d / "wide.pgm", b"P5\n" + b"9" * 5000 + b" 10\n255\n"),
        _write(d / "maxval.pgm", b"P5\n4 2\n100\n" + bytes([0, 50, 100, 100, 100, 100, 100, 100])),
        _write(d / "huge.png", huge_png),
        _write(d / "cut.png", png[: len(png) // 2]),
        _write(d / "roles.geojson", geojson([square], role=None)),
        _write(d / "rolelist.geojson", geojson([square]).replace(b'"boundary"', b'["boundary"]')),
        _write(d / "hole.geojson", geojson([square, [[20, 20], [30, 20], [30, 30], [20, 20]]])),
        _write(d / "nan.geojson", geojson([square]).replace(b"10]", b"1e999]")),
        _write(d / "empty.png", b""),
        _write(d / "noise.bin", np.random.default_rng(1).bytes(3000)),
        str(d / "folder"),
        "/dev/zero",
        str(d / ("n" * 300 + ".png")),
    ]
    maps = [
        str(d / "m.cdtmap"),
        str(d / "m.cdtinit"),
        _write(d / "cut.cdtmap", map_bytes[: len(map_bytes) // 3]),
        _write(d / "flip.cdtmap", map_bytes[:-5] + bytes([map_bytes[-5] ^ 1]) + map_bytes[-4:]),
        str(d / "rooms.png"),
        "/dev/zero",
        str(d / "folder"),
        str(d / "missing.cdtmap"),
    ]
    for name, key, value in (("shape", "raster_shape", [10**18, 10**18]), ("tiny", "frame", None)):
        doc = read_document(d / "m.cdtmap", format="cdtmap", max_version=cdtmap.VERSION)
        doc.meta[key] = value if value is not None else {**doc.meta["frame"], "scale": [1e-320] * 2}
        write_document(d / f"{name}.cdtmap", doc)
        maps.append(str(d / f"{name}.cdtmap"))
    other = api.build_map(d / "g.geojson")
    other.meta["map_id"] = m.map_id  # re-signed with the first map's id
    other.save(d / "resigned.cdtmap")
    maps.append(str(d / "resigned.cdtmap"))
    inits = [str(d / "m.cdtinit"), str(d / "m.cdtmap"), "/dev/zero", str(d / "missing.cdtinit")]
    goals = [
        _write(d / "goals.txt", b"35 35\n30,5\n# comment\n5 35\n"),
        _write(d / "ff.txt", b"35 35\n\xff\xfe 1\n"),
        _write(d / "long.txt", b"35 35\n" + b"7" * 100_000 + b"\n"),
        _write(d / "bad.txt", b"35 35\nnot a goal\n"),
        "/dev/zero",
        "-",
    ]
    return {"dir": [str(d)], "sources": sources, "maps": maps, "inits": inits, "goals": goals}


NUMBERS = ["5", "17", "35", "0", "-0", "0.5", "-5e6", "1e308", "-1e308", "1e-320", "nan", "inf"]
NUMBERS += ["x", "9" * 400, "1e200", "1e99", "-1e99", "60", "40"]
number = st.sampled_from(NUMBERS)
point = st.tuples(number, number)


def _pick(items):
    return st.sampled_from(items)


@st.composite
def command(draw, pool) -> tuple[list[str], str]:
    """(arguments, the input that a -o equal to it would overwrite)."""
    kind = draw(
        _pick(
            [
                "build-map",
                "set-init",
                "get-goal",
                "info",
                "export",
                "render",
                "distance-field",
                "plan",
                "cache",
            ]
        )
    )
    out_names = {
        "build-map": ["o.cdtmap", "o.png", "a" * 300 + ".cdtmap"],
        "set-init": ["o.cdtinit", "o.cdtmap"],
        "export": ["o.geojson", "o.cdtmap", "o.json"],
        "render": ["o.png", "o.jpg"],
        "distance-field": ["o.npy", "o.png", "o.tiff", "o.txt"],
    }
    if kind in ("build-map", "plan"):
        first = draw(_pick(pool["sources"]))
    elif kind in ("get-goal", "distance-field"):
        first = draw(_pick(pool["inits"]))
    else:
        first = draw(_pick(pool["maps"]))
    args = [kind, first]
    if kind == "cache":
        args = ["cache", draw(_pick(["list", "clear"])), "--cache-dir", "cache"]
        if args[1] == "list" and draw(st.booleans()):
            args.append("--json")
        return args, ""
    if kind in ("set-init", "plan"):
        args += ["--start", *draw(point)]
    if kind in ("get-goal", "plan", "render"):
        for g in draw(st.lists(point, max_size=3)):
            args += ["--goal", *g]
        if kind != "render" and draw(st.booleans()):
            args += ["--goals", draw(_pick(pool["goals"]))]
        if kind != "render" and draw(st.booleans()):
            args += ["--format", draw(_pick(["text", "json", "jsonl", "csv", "geojson"]))]
        if kind != "render" and draw(st.booleans()):
            args.append("--snap")
        if kind == "get-goal" and draw(st.booleans()):
            args += ["--map", draw(_pick(pool["maps"]))]
    if kind == "render" and draw(st.booleans()):
        args += ["--max-size", draw(_pick(["16", "5", "100000", "x"]))]
    if kind == "render" and draw(st.booleans()):
        args += ["--init", draw(_pick(pool["inits"]))]
        if draw(st.booleans()):
            args.append("--distance")
    if kind == "distance-field" and draw(st.booleans()):
        args += ["--scale", draw(_pick(["0.5", "2", "1000", "1e-300", "nan", "-1"]))]
    if kind == "build-map":
        for opt, values in draw(
            st.lists(
                _pick(
                    [
                        ("--simplify", ["0", "1", "-1", "1e308", "nan"]),
                        ("--inflate", ["0", "0.5", "1e200", "-2"]),
                        ("--close", ["0", "1", "99999"]),
                        ("--max-pixels", ["10", "0", "1000000"]),
                        ("--occupied-thresh", ["0.5", "2", "nan"]),
                        ("--frame", ["world", "pixel", "geojson"]),
                    ]
                ),
                max_size=2,
            )
        ):
            args += [opt, draw(_pick(values))]
    if kind == "plan":
        args += ["--cache-dir", "cache", "-q"]
        if draw(st.booleans()):
            args += ["--cache-max", draw(_pick(["1", "1k", "2G", "lots", "-1"]))]
        if draw(st.booleans()):
            args += ["--inflate", draw(_pick(["0.5", "1e200", "nan"]))]
    if kind in out_names:
        own = [first] if first.startswith(pool["dir"][0]) else []  # never a device as output
        out = draw(_pick(out_names[kind] + own))
        args += ["-o", out]
    return args, first


def _snapshot(folder: Path) -> dict:
    return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in folder.rglob("*") if p.is_file()}


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


#: Every fuzz test: CDT_FUZZ_EXAMPLES examples (24 by default, then derandomized).
FUZZ = settings(
    max_examples=int(os.environ.get("CDT_FUZZ_EXAMPLES", "24")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
    derandomize="CDT_FUZZ_EXAMPLES" not in os.environ,
    database=None,
)
NEEDS_DEV_ZERO = pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")


@NEEDS_DEV_ZERO
@FUZZ
@given(data=st.data())
def test_hostile_command_lines(pool, data):
    args, _ = data.draw(command(pool))
    pool_dir = Path(pool["dir"][0])
    before = _snapshot(pool_dir)
    out = Path(tempfile.mkdtemp(prefix="cdt-fuzz-"))
    try:
        env = {**os.environ, "PYTHONPATH": str(REPO), "XDG_CACHE_HOME": str(out / "xdg")}
        env.pop("CDT_DEBUG", None)
        with open("/dev/zero", "rb") as stdin:  # --goals - reads an endless stdin
            r = subprocess.run(
                [sys.executable, "-m", "cdt_cli", *args],
                cwd=out,
                stdin=stdin,
                capture_output=True,
                env=env,
                preexec_fn=_limit,
                timeout=120,
            )
        err = r.stderr.decode("utf-8", "replace")
        shown = f"cdt {' '.join(a[:60] for a in args)}\n{err[-2000:]}"
        assert r.returncode in ALLOWED_EXITS, shown
        assert "Traceback" not in err and "internal error" not in err, shown
        assert "Warning" not in err, shown
        lines = err.strip().splitlines()
        if lines and lines[0].startswith("Usage: cdt "):  # a usage error: usage, then the error
            assert r.returncode == 2 and len(lines) == 2, shown
            lines = lines[1:]
        assert all(line.startswith(("cdt: ", "  ")) for line in lines), shown
        assert all(len(line) < 1000 for line in lines), shown
        if r.returncode == 2:  # bad input or usage
            assert any(x.startswith("cdt: error:") for x in lines), shown
        if r.returncode == 4:  # a goal not in free space, said unless -q
            assert "-q" in args or any(x.startswith("cdt: ") for x in lines), shown
        assert _snapshot(pool_dir) == before, f"an input was touched: {shown}"
        assert not list(pool_dir.glob(".*.tmp")), shown
    finally:
        shutil.rmtree(out, ignore_errors=True)


# --- crafted containers: valid digests, hostile contents (issue 21) -----------------------


def _mutate(draw, arrays: dict, kind: str) -> str:
    """Change one array of a map or init in a way an attacker who rewrites the digests could;
    the name of the change (for the failure message)."""
    a = arrays
    if kind == "init":
        change = draw(_pick(["cycle", "parent", "g", "candidates", "pointers", "roots", "start"]))
        n = len(a["parent"])
        if change == "cycle":  # k roots pointing round in a ring, at one distance
            k = draw(st.integers(1, min(4, n)))
            ring = draw(st.permutations(range(n)))[:k]
            for i, j in zip(ring, ring[1:] + ring[:1], strict=True):
                a["parent"][i] = j
                a["g"][i] = a["g"][ring[0]]
        elif change == "parent":
            a["parent"][:] = draw(st.lists(st.integers(-1, n - 1), min_size=n, max_size=n))
        elif change == "g":
            a["g"] *= draw(_pick([-1.0, 0.0, 1e305, np.inf, np.nan]))
        elif change == "candidates":
            col = draw(st.integers(0, a["cand_table"].shape[1] - 1))
            a["cand_table"][:, col] *= draw(_pick([-1.0, 1e305, 1e-305, np.inf]))
        elif change == "pointers":  # still a valid CSR, over other cells
            counts = np.diff(a["cand_ptr"])
            a["cand_ptr"][1:] = np.cumsum(draw(st.permutations(counts.tolist())))
        elif change == "roots":
            a["cand_root"][:] = draw(st.integers(0, n - 1))
        else:
            a["start"][:] = draw(_pick([[1e305, 1e305], [-5.0, 17.0], [5.0, 1e-320]]))
        return change
    change = draw(_pick(["corners", "permute", "cells", "cutlines", "grid", "buckets"]))
    if change == "corners":
        a["corners"] *= draw(_pick([1e305, 1e50, -1.0, 1e-300]))
    elif change == "permute":  # cells and rings now name other corners
        a["corners"][:] = a["corners"][draw(st.permutations(range(len(a["corners"]))))]
    elif change == "cells":
        a["cell_corners"][:] = draw(st.permutations(a["cell_corners"].tolist()))
    elif change == "cutlines":
        a["cutline_cells"][:] = a["cutline_cells"][:, ::-1]
        a["cutlines"][:] = a["cutlines"][::-1]
    elif change == "grid":
        a["loc_origin"][:] += draw(_pick([1e6, -1e6, 1e300]))
        a["loc_size"][:] *= draw(_pick([1e-300, 1e300, 0.5]))
    else:
        a["loc_bucket_cells"][:] = draw(_pick([0, len(a["cell_ptr"]) - 2]))
    return change


@NEEDS_DEV_ZERO
@FUZZ
@given(data=st.data())
def test_crafted_containers_with_recomputed_digests(pool, data):
    """A map or init rewritten with its digests recomputed (a parent cycle, corners times
    1e305, cells naming other corners, ...): every command ends in bounded time with exit
    0, 2, 3 or 4, one line, no traceback."""
    d = Path(pool["dir"][0])
    kind = data.draw(_pick(["map", "init"]))
    out = Path(tempfile.mkdtemp(prefix="cdt-crafted-"))
    try:
        name = "m.cdtmap" if kind == "map" else "m.cdtinit"
        doc = read_document(d / name, format=name[2:], max_version=9)
        doc.arrays = {k: np.array(v) for k, v in doc.arrays.items()}
        with np.errstate(all="ignore"):  # inf * 0 is one of the contents drawn
            change = _mutate(data.draw, doc.arrays, kind)
        crafted = out / f"crafted.{name[2:]}"
        write_document(crafted, doc)
        if kind == "init":
            args = data.draw(
                _pick(
                    [
                        ["get-goal", crafted, "--map", d / "m.cdtmap", "--goal", "35", "35"],
                        ["get-goal", crafted, "--map", d / "m.cdtmap", "--goals", d / "goals.txt"],
                        [
                            "render",
                            d / "m.cdtmap",
                            "--init",
                            crafted,
                            "--goal",
                            "35",
                            "35",
                            "--distance",
                            "-o",
                            "r.png",
                        ],
                        ["distance-field", crafted, "--map", d / "m.cdtmap", "-o", "f.npy"],
                        ["info", crafted],
                    ]
                )
            )
        else:
            args = data.draw(
                _pick(
                    [
                        ["set-init", crafted, "--start", "5", "17", "-o", "i.cdtinit"],
                        ["render", crafted, "-o", "r.png"],
                        ["export", crafted, "-o", "e.geojson"],
                        ["info", crafted],
                        ["get-goal", d / "m.cdtinit", "--map", crafted, "--goal", "35", "35"],
                    ]
                )
            )
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        env.pop("CDT_DEBUG", None)
        r = subprocess.run(
            [sys.executable, "-m", "cdt_cli", *map(str, args)],
            cwd=out,
            capture_output=True,
            env=env,
            preexec_fn=_limit,
            timeout=120,  # a parent cycle used to spin here forever
        )
        err = r.stderr.decode("utf-8", "replace")
        shown = f"{kind} {change}: cdt {' '.join(str(a)[-60:] for a in args)}\n{err[-2000:]}"
        assert r.returncode in ALLOWED_EXITS, shown
        assert "Traceback" not in err and "internal error" not in err, shown
        if r.returncode == 2:
            assert err.strip().splitlines()[-1].startswith("cdt: error:"), shown
    finally:
        shutil.rmtree(out, ignore_errors=True)
