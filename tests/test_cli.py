"""The cdt command end to end: build-map -> set-init -> get-goal, formats, exit codes."""

from __future__ import annotations

import csv
import io
import json

import cv2
import numpy as np
import pytest
from cli_run import run_cli
from rooms_map import write_rooms

from cdt_cli.api import build_map, load_init


@pytest.fixture(scope="module")
def two_rooms(tmp_path_factory):
    """A 60x40 map: a room with a box obstacle, and a walled-off second room."""
    d = write_rooms(tmp_path_factory.mktemp("rooms"))
    code, out, err = run_cli(
        "build-map", d / "rooms.png", "-o", d / "rooms.cdtmap", "--simplify", "0"
    )
    assert code == 0, err
    code, out, err = run_cli(
        "set-init", d / "rooms.cdtmap", "--start", "5", "17", "-o", d / "rooms.cdtinit"
    )
    assert code == 0, err
    return d


def _jsonl(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def test_path_goes_around_the_box(two_rooms):
    code, out, err = run_cli(
        "get-goal", two_rooms / "rooms.cdtinit", "--goal", "30", "17", "--format", "jsonl"
    )
    assert code == 0, err
    (r,) = _jsonl(out)
    assert r["reachable"] and r["goal"] == [30.0, 17.0]
    path = np.array(r["path"])
    assert path[0].tolist() == [5.0, 17.0] and path[-1].tolist() == [30.0, 17.0]
    seg = np.hypot(*np.diff(path, axis=0).T).sum()
    assert seg == pytest.approx(r["length"], rel=1e-12)
    # the box blocks the straight line, so the path bends at one of its corners
    corners = {(15.0, 10.0), (22.0, 10.0), (15.0, 25.0), (22.0, 25.0)}
    assert {tuple(p) for p in path[1:-1]} <= corners and len(path) >= 3
    # and it is the shorter of the two ways round
    up = np.hypot(10, 7) + 7 + np.hypot(8, 7)
    assert r["length"] == pytest.approx(up, rel=1e-12)


def test_cli_agrees_with_api_in_every_format(two_rooms):
    goals = [(3.0, 3.0), (35.0, 30.0), (20.0, 5.0), (12.5, 39.0)]
    init = load_init(two_rooms / "rooms.cdtinit")
    want = init.distances(np.array(goals))
    args = ["get-goal", two_rooms / "rooms.cdtinit"]
    for g in goals:
        args += ["--goal", str(g[0]), str(g[1])]
    code, out, _ = run_cli(*args, "--format", "jsonl")
    assert code == 0
    assert [r["length"] for r in _jsonl(out)] == pytest.approx(want.tolist(), rel=1e-12)
    code, out, _ = run_cli(*args, "--format", "json")
    assert [r["length"] for r in json.loads(out)] == pytest.approx(want.tolist(), rel=1e-12)
    code, out, _ = run_cli(*args, "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert [float(r["length"]) for r in rows] == pytest.approx(want.tolist(), rel=1e-9)
    code, out, _ = run_cli(*args, "--format", "geojson")
    fc = json.loads(out)
    assert fc["type"] == "FeatureCollection" and len(fc["features"]) == len(goals)
    assert all(f["geometry"]["type"] == "LineString" for f in fc["features"])
    code, out, _ = run_cli(*args, "--format", "text")
    assert out.count("length ") == len(goals)


def test_goals_file_and_stdin(two_rooms, tmp_path):
    text = "# stations\n3,3\n35 30  # dock\n\n20.0, 5\n"
    f = tmp_path / "goals.txt"
    f.write_text(text)
    code, out, _ = run_cli(
        "get-goal", two_rooms / "rooms.cdtinit", "--goals", f, "--format", "jsonl"
    )
    assert code == 0 and [r["goal"] for r in _jsonl(out)] == [[3, 3], [35, 30], [20, 5]]
    code, out2, _ = run_cli(
        "get-goal", two_rooms / "rooms.cdtinit", "--goals", "-", "--format", "jsonl", stdin=text
    )
    assert code == 0 and out2 == out


def test_unreachable_goal_exits_3_and_others_are_answered(two_rooms):
    code, out, _ = run_cli(
        "get-goal",
        two_rooms / "rooms.cdtinit",
        "--goal",
        "50",
        "20",
        "--goal",
        "3",
        "3",
        "--format",
        "jsonl",
    )
    assert code == 3
    far, near = _jsonl(out)
    assert far["reachable"] is False and far["length"] is None and far["path"] is None
    assert near["reachable"] is True


@pytest.mark.parametrize(
    "goal,why",
    [
        (("18", "15"), "inside an obstacle"),
        (("-5", "3"), "outside the map"),
        (("nan", "3"), "finite"),
    ],
)
def test_goal_not_free_exits_4_with_a_message(two_rooms, goal, why):
    """A goal outside free space: exit 4, the other goals answered; a goal that is not a
    number is bad input: exit 2."""
    code, out, err = run_cli(
        "get-goal",
        two_rooms / "rooms.cdtinit",
        "--goal",
        *goal,
        "--goal",
        "3",
        "3",
        "--format",
        "jsonl",
    )
    assert code == (2 if why == "finite" else 4)
    assert why in err and "Traceback" not in err
    if why != "finite":
        bad, ok = _jsonl(out)
        assert "error" in bad and ok["reachable"]


def test_snap_moves_goal_to_nearest_free_point(two_rooms):
    code, out, err = run_cli(
        "get-goal", two_rooms / "rooms.cdtinit", "--goal", "18", "11", "--snap", "--format", "jsonl"
    )
    assert code == 0, err
    (r,) = _jsonl(out)
    assert r["goal"] == [18.0, 10.0] and r["snapped_from"] == [18.0, 11.0]


def test_start_in_obstacle_is_refused(two_rooms, tmp_path):
    out_file = tmp_path / "x.cdtinit"
    code, _, err = run_cli(
        "set-init", two_rooms / "rooms.cdtmap", "--start", "18", "15", "-o", out_file
    )
    assert code == 2 and "inside an obstacle" in err and not out_file.exists()
    code, _, err = run_cli(
        "set-init", two_rooms / "rooms.cdtmap", "--start", "18", "15", "--snap", "-o", out_file
    )
    assert code == 0 and "snapped" in err and out_file.exists()


def test_moved_map_and_mismatched_map(two_rooms, tmp_path):
    m = build_map(two_rooms / "rooms.png")
    m.save(tmp_path / "a.cdtmap")
    m.set_init((3, 3)).save(tmp_path / "a.cdtinit")
    moved = tmp_path / "moved.cdtmap"
    (tmp_path / "a.cdtmap").rename(moved)
    code, _, err = run_cli("get-goal", tmp_path / "a.cdtinit", "--goal", "30", "30")
    assert code == 2 and "--map" in err
    code, out, _ = run_cli("get-goal", tmp_path / "a.cdtinit", "--goal", "30", "30", "--map", moved)
    assert code == 0 and "length" in out
    img = np.full((30, 30), 255, np.uint8)
    img[10:12, 5:20] = 0
    cv2.imwrite(str(tmp_path / "other.png"), img)
    build_map(tmp_path / "other.png").save(tmp_path / "other.cdtmap")
    code, _, err = run_cli(
        "get-goal", tmp_path / "a.cdtinit", "--goal", "3", "3", "--map", tmp_path / "other.cdtmap"
    )
    assert code == 2 and "another map" in err


def test_encoding_lists_the_cells_of_the_path(two_rooms):
    code, out, _ = run_cli(
        "get-goal",
        two_rooms / "rooms.cdtinit",
        "--goal",
        "30",
        "17",
        "--format",
        "jsonl",
        "--encoding",
    )
    (r,) = _jsonl(out)
    init = load_init(two_rooms / "rooms.cdtinit")
    cells = r["encoding"]
    assert cells[0] in init.map.locator.cells_at((5.0, 17.0))
    assert cells[-1] in init.map.locator.cells_at((30.0, 17.0))
    t = init.map.topology
    joined = {tuple(sorted(p)) for p in t.cutline_cells.tolist()}
    assert all(tuple(sorted(p)) in joined for p in zip(cells, cells[1:], strict=False))


def test_info_export_render(two_rooms, tmp_path):
    code, out, _ = run_cli("info", two_rooms / "rooms.cdtmap", "--json")
    d = json.loads(out)
    assert code == 0 and d["components"] == 2 and d["holes"] == 1
    code, out, _ = run_cli("info", two_rooms / "rooms.cdtinit", "--json")
    assert code == 0 and json.loads(out)["start"] == [5.0, 17.0]
    code, _, _ = run_cli("export", two_rooms / "rooms.cdtmap", "-o", tmp_path / "m.geojson")
    roles = {
        f["properties"]["role"]
        for f in json.loads((tmp_path / "m.geojson").read_text())["features"]
    }
    assert code == 0 and roles == {"free", "cell", "cutline"}
    code, _, _ = run_cli("render", two_rooms / "rooms.cdtmap", "-o", tmp_path / "m.png")
    assert code == 0 and cv2.imread(str(tmp_path / "m.png")) is not None


def test_build_map_json_summary_satisfies_euler(two_rooms):
    code, out, _ = run_cli(
        "build-map", two_rooms / "rooms.png", "-o", two_rooms / "again.cdtmap", "--json"
    )
    s = json.loads(out)
    assert code == 0
    assert s["cutlines"] == s["cells"] - s["components"] + s["holes"]


def test_text_lengths_keep_their_digits_at_any_scale(tmp_path):
    """Text output gives a length to the 12 significant digits of its points, whatever the
    map's unit: at 0.1 mm a pixel a length of a few millimetres kept 6 decimals, two or three
    digits, before."""
    img = np.full((40, 60), 255, np.uint8)
    img[10:25, 15:22] = 0
    cv2.imwrite(str(tmp_path / "small.pgm"), img)
    meta = {"image": "small.pgm", "resolution": 0.0001, "origin": [0.0, 0.0, 0.0]}
    meta |= {"negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    (tmp_path / "small.yaml").write_text(json.dumps(meta))  # JSON is YAML
    code, _, err = run_cli(
        "build-map", tmp_path / "small.yaml", "-o", tmp_path / "small.cdtmap", "--simplify", "0"
    )
    assert code == 0, err
    args = ["path", tmp_path / "small.cdtmap", "--start", "0.0005", "0.0023"]
    args += ["--goal", "0.0030", "0.0023", "--goal", "0.0031", "0.0005"]
    code, out, err = run_cli(*args, "--format", "jsonl")
    assert code == 0, err
    want = [r["length"] for r in _jsonl(out)]
    code, out, err = run_cli(*args)
    assert code == 0, err
    got = [
        float(line.split("length ")[1].split(",")[0])
        for line in out.splitlines()
        if "length " in line
    ]
    assert len(got) == 2 and all(w < 0.01 for w in want)
    assert got == pytest.approx(want, rel=1e-11)
