"""cdt plan and its cache: hits skip build and SetInit, keys follow content and options, damaged
entries are rebuilt, concurrent fills both succeed; cdt cache list / clear."""

from __future__ import annotations

import json
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pytest
from cli_run import CDT, run_cli
from rooms_map import write_rooms

from cdt_cli import api
from cdt_cli.cli.plan_cache import default_cache_dir, entry_for, init_key, map_key

REPO = Path(__file__).resolve().parents[1]
GOALS = ("--goal", "35", "35", "--goal", "30", "5", "--goal", "5", "35")


@pytest.fixture()
def rooms(tmp_path):
    """A 60x40 map: a room with a box obstacle, and a walled-off second room."""
    return write_rooms(tmp_path)


def _plan(d: Path, *args: str, src: str = "rooms.png") -> tuple[int, str, str]:
    return run_cli("plan", d / src, "--cache-dir", d / "cache", *args)


def _forbid_work(monkeypatch, build: bool = True, set_init: bool = True) -> None:
    def boom(*a, **k):
        raise AssertionError("the cache should have answered")

    if build:
        monkeypatch.setattr(api, "build_map", boom)
    if set_init:
        monkeypatch.setattr(api.Map, "set_init", boom)


def _jsonl(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines()]


def test_second_call_does_no_build_and_no_set_init(rooms, monkeypatch):
    first = _plan(rooms, "--start", "5", "17", *GOALS, "--format", "jsonl")
    assert first[0] == 0, first[2]
    assert "not in the cache" in first[2]
    _forbid_work(monkeypatch)
    second = _plan(rooms, "--start", "5", "17", *GOALS, "--format", "jsonl")
    assert second[:2] == first[:2]
    assert "from the cache" in second[2]


def test_answers_equal_the_three_command_pipeline(rooms):
    code, out, err = _plan(rooms, "--start", "5", "17", *GOALS, "--format", "jsonl", "-q")
    assert code == 0 and err == ""
    init = api.build_map(rooms / "rooms.png").set_init((5, 17))
    want = init.get_goals([(35, 35), (30, 5), (5, 35)])
    got = _jsonl(out)
    assert [d["length"] for d in got] == pytest.approx([r.length for r in want], rel=1e-12)
    for d, r in zip(got, want, strict=True):
        assert np.allclose(d["path"], r.path)


@pytest.mark.parametrize("fmt", ["text", "json", "jsonl", "csv", "geojson"])
def test_output_is_get_goals_output(rooms, fmt):
    code, out, _ = _plan(rooms, "--start", "5", "17", *GOALS, "--format", fmt, "-q")
    assert code == 0
    entry = next((rooms / "cache").glob("*/init-*.cdtinit"))
    assert run_cli("get-goal", entry, *GOALS, "--format", fmt)[:2] == (0, out)


def test_new_start_reuses_the_map(rooms, monkeypatch):
    assert _plan(rooms, "--start", "5", "17", *GOALS)[0] == 0
    _forbid_work(monkeypatch, set_init=False)
    code, _, err = _plan(rooms, "--start", "30", "35", *GOALS)
    assert code == 0
    assert "map from the cache" in err and "SetInit for start (30, 35)" in err
    assert len(list((rooms / "cache").glob("*/init-*.cdtinit"))) == 2


def test_key_follows_content_not_name(rooms, monkeypatch):
    assert _plan(rooms, "--start", "5", "17", *GOALS)[0] == 0
    (rooms / "copy.png").write_bytes((rooms / "rooms.png").read_bytes())
    _forbid_work(monkeypatch)
    assert _plan(rooms, "--start", "5", "17", *GOALS, src="copy.png")[0] == 0
    monkeypatch.undo()
    img = cv2.imread(str(rooms / "rooms.png"), cv2.IMREAD_GRAYSCALE)
    img[30:35, 25:30] = 0
    cv2.imwrite(str(rooms / "copy.png"), img)
    code, _, err = _plan(rooms, "--start", "5", "17", *GOALS, src="copy.png")
    assert code == 0 and "building the map" in err


def test_every_result_changing_option_is_in_the_key(rooms):
    base = {"unknown": "obstacle", "inflate": 0.0, "simplify": None}
    keys = {
        map_key("d", ".png", base),
        map_key("d", ".png", {**base, "inflate": 1.5}),
        map_key("d", ".png", {**base, "simplify": 0.0}),
        map_key("d", ".png", {**base, "unknown": "free"}),
        map_key("e", ".png", base),
        map_key("d", ".pgm", base),
    }
    assert len(keys) == 6
    k = map_key("d", ".png", base)
    assert init_key(k, (1.0, 2.0), False) == init_key(k, (1, 2), False)
    assert len({init_key(k, (1, 2), False), init_key(k, (1, 2.0000001), False)}) == 2
    assert init_key(k, (1, 2), True) != init_key(k, (1, 2), False)


def test_inflate_builds_another_map(rooms):
    assert _plan(rooms, "--start", "5", "17", *GOALS)[0] == 0
    code, _, err = _plan(rooms, "--start", "5", "17", *GOALS, "--inflate", "1")
    assert code == 0 and "building the map" in err
    assert len(list((rooms / "cache").glob("*/map.cdtmap"))) == 2


def test_ros_yaml_key_covers_its_image(tmp_path, monkeypatch):
    img = np.full((30, 40), 254, np.uint8)
    img[10:20, 10:20] = 0
    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    args = ("--start", "0.5", "0.5", "--goal", "3.5", "2.5")
    assert _plan(tmp_path, *args, src="m.yaml")[0] == 0
    _forbid_work(monkeypatch)
    assert _plan(tmp_path, *args, src="m.yaml")[0] == 0
    monkeypatch.undo()
    img[22:25, 30:35] = 0
    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    code, _, err = _plan(tmp_path, *args, src="m.yaml")
    assert code == 0 and "building the map" in err


def _damage_truncate(p: Path) -> None:
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _damage_flip(p: Path) -> None:
    b = bytearray(p.read_bytes())
    b[len(b) // 2] ^= 0x10
    p.write_bytes(bytes(b))


def _damage_wrong_format(p: Path) -> None:
    other = next(q for q in p.parent.iterdir() if q.suffix in (".cdtmap", ".cdtinit") and q != p)
    p.write_bytes(other.read_bytes())


@pytest.mark.parametrize("damage", [_damage_truncate, _damage_flip, _damage_wrong_format])
@pytest.mark.parametrize("which", ["map.cdtmap", "init-*.cdtinit"])
def test_damaged_entry_is_rebuilt(rooms, damage, which):
    args = ("--start", "5", "17", *GOALS, "--format", "jsonl")
    code, want, _ = _plan(rooms, *args)
    assert code == 0
    target = next((rooms / "cache").glob(f"*/{which}"))
    damage(target)
    code, out, err = _plan(rooms, *args)
    assert code == 0, err
    assert out == want
    assert "damaged" in err
    code, out, err = _plan(rooms, *args)  # repaired: a clean hit now
    assert (code, out) == (0, want) and "map and SetInit from the cache" in err


def test_concurrent_fills_both_succeed(rooms):
    cmd = [*CDT, "plan", str(rooms / "rooms.png"), "--start", "5", "17"]
    cmd += [*GOALS, "--format", "jsonl", "--cache-dir", str(rooms / "cache")]

    def run(_: int) -> subprocess.CompletedProcess:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=120)

    with ThreadPoolExecutor(3) as pool:
        results = list(pool.map(run, range(3)))
    assert all(r.returncode == 0 for r in results), [r.stderr for r in results]
    assert len({r.stdout for r in results}) == 1
    leftovers = [p for p in (rooms / "cache").rglob("*") if p.name.endswith(".tmp")]
    assert leftovers == []
    assert run_cli(*cmd[len(CDT) :])[:2] == (0, results[0].stdout)


def test_exit_codes_as_get_goal(rooms):
    code, out, err = _plan(rooms, "--start", "5", "17", "--goal", "50", "20", "--format", "jsonl")
    assert code == 3 and _jsonl(out)[0]["reachable"] is False
    code, out, err = _plan(rooms, "--start", "5", "17", "--goal", "18", "15")
    assert code == 4 and "inside an obstacle" in err


@pytest.mark.parametrize(
    "args, words",
    [
        (("--start", "5", "17"), "no goals"),
        (("--start", "5", "x", "--goal", "1", "1"), "--start"),
        (("--start", "5", "17", "--goal", "1", "nan"), "--goal"),
        (("--start", "18", "15", "--goal", "1", "1"), "inside an obstacle"),
        (("--start", "5", "17", "--goal", "1", "1", "--format", "xml"), "--format"),
        (("--start", "5", "17", "--goal", "1", "1", "--bogus"), "--bogus"),
        (("--start", "5", "17", "--goals", "missing.txt"), "missing.txt"),
    ],
)
def test_bad_input_is_one_line_exit_2(rooms, args, words):
    code, out, err = _plan(rooms, *args)
    assert code == 2 and out == ""
    errors = [line for line in err.splitlines() if line.startswith("cdt: error:")]
    assert len(errors) == 1 and words in errors[0] and "Traceback" not in err, err


def test_missing_input_stores_nothing(tmp_path):
    code, _, err = run_cli(
        "plan",
        tmp_path / "nope.png",
        "--start",
        "1",
        "1",
        "--goal",
        "2",
        "2",
        "--cache-dir",
        tmp_path / "cache",
    )
    assert code == 2 and "nope.png" in err
    assert not list(tmp_path.glob("cache/*/*.cdtmap"))


def test_default_cache_dir_follows_xdg():
    assert default_cache_dir({"XDG_CACHE_HOME": "/x/y"}) == Path("/x/y/cdt")
    assert default_cache_dir({}) == Path.home() / ".cache" / "cdt"
    assert default_cache_dir({"XDG_CACHE_HOME": "relative"}) == Path.home() / ".cache" / "cdt"


def test_plan_uses_xdg_cache_home(rooms, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(rooms / "xdg"))
    code, _, _ = run_cli("plan", rooms / "rooms.png", "--start", "5", "17", *GOALS)
    assert code == 0
    entry = entry_for(rooms / "rooms.png", (5.0, 17.0), _default_options())
    assert entry.root == rooms / "xdg" / "cdt" and entry.is_filled()


def _default_options() -> dict:
    return {
        "occupied_thresh": None,
        "free_thresh": None,
        "negate": None,
        "unknown": "obstacle",
        "frame": None,
        "simplify": None,
        "inflate": 0.0,
        "close": 0,
    }


def test_cache_list_and_clear(rooms):
    cache = rooms / "cache"
    assert _plan(rooms, "--start", "5", "17", *GOALS)[0] == 0
    assert _plan(rooms, "--start", "30", "35", *GOALS, "--inflate", "1")[0] == 0
    (cache / "notes.txt").write_text("not ours")
    code, out, _ = run_cli("cache", "list", "--cache-dir", cache, "--json")
    assert code == 0
    listing = json.loads(out)
    entries = listing["entries"]
    assert len(entries) == 2
    assert {Path(e["input"]).name for e in entries} == {"rooms.png"}
    assert sorted(tuple(s) for e in entries for s in e["starts"]) == [(5, 17), (30, 35)]
    assert {e["options"]["inflate"] for e in entries} == {0.0, 1.0}
    on_disk = sum(p.stat().st_size for p in cache.glob("*/*"))
    assert listing["total_bytes"] == on_disk > 0
    assert all(0 <= e["age_seconds"] < 600 for e in entries)
    code, text, _ = run_cli("cache", "list", "--cache-dir", cache)
    assert code == 0 and "rooms.png" in text and "(30, 35)" in text and "inflate=1.0" in text
    code, out, _ = run_cli("cache", "clear", "--cache-dir", cache)
    assert code == 0 and "removed 2 cached maps" in out
    assert sorted(p.name for p in cache.iterdir()) == ["CACHEDIR.TAG", "notes.txt"]
    assert json.loads(run_cli("cache", "list", "--cache-dir", cache, "--json")[1])["entries"] == []
    assert "removed 0" in run_cli("cache", "clear", "--cache-dir", rooms / "absent")[1]
