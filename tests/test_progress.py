"""Progress on stderr: slow stages as plain lines off a terminal, a live line on one, and
nothing with --quiet."""

from __future__ import annotations

import io
import json
import re
import time

import pytest
from cli_run import run_cli
from data_paths import MAPS

from cdt_cli.cli.progress import Stages

MAZE = MAPS / "maze.png"
LINE = re.compile(r"^cdt: (.+) \.\.\. (\d+\.\d) s$")


def _stages(err: str) -> list[str]:
    lines = err.strip().splitlines()
    assert all(LINE.match(ln) for ln in lines), err
    return [LINE.match(ln).group(1) for ln in lines]


def test_build_and_set_init_print_their_stages_as_plain_lines(tmp_path, monkeypatch):
    monkeypatch.setenv("CDT_PROGRESS_SECONDS", "0")  # show every stage, however quick
    out = tmp_path / "maze.cdtmap"
    code, _, err = run_cli("build-map", MAZE, "-o", out)
    assert code == 0, err
    assert _stages(err) == [
        "reading maze.png",
        "tracing and simplifying free-space boundaries",
        "convex dissection",
        "point location",
        "writing maze.cdtmap",
    ]
    assert "\r" not in err and "\033" not in err  # not a terminal: no live line
    code, _, err = run_cli("set-init", out, "--start", "15", "15", "-o", tmp_path / "i.cdtinit")
    assert code == 0, err
    assert _stages(err) == ["loading maze.cdtmap", "SetInit", "writing i.cdtinit"]


@pytest.mark.parametrize("command", ["build-map", "set-init"])
def test_quiet_prints_nothing(tmp_path, monkeypatch, command):
    monkeypatch.setenv("CDT_PROGRESS_SECONDS", "0")
    cdtmap = tmp_path / "maze.cdtmap"
    assert run_cli("build-map", MAZE, "-q", "-o", cdtmap)[0] == 0
    args = (MAZE, "-o", tmp_path / "m.cdtmap")
    if command == "set-init":
        args = (cdtmap, "--start", "15", "15", "-o", tmp_path / "i.cdtinit")
    code, out, err = run_cli(command, *args, "-q")
    assert code == 0 and err == "" and out == "", (out, err)
    code, out, err = run_cli(command, *args, "-q", "--json")  # asked for: still printed
    assert code == 0 and err == "" and json.loads(out)["output"] == str(args[-1])


def test_plan_shows_its_stages_as_build_map_does_and_the_cache_as_notices(tmp_path, monkeypatch):
    monkeypatch.setenv("CDT_PROGRESS_SECONDS", "0")
    # two goals: one alone is answered by a point-to-point search, with no SetInit to cache
    args = ("plan", MAZE, "--start", "15", "15", "--goal", "25", "15", "--goal", "15", "25")
    args += ("--cache-dir", tmp_path / "cache")
    code, _, err = run_cli(*args)
    assert code == 0, err
    lines = err.strip().splitlines()
    notices = [ln for ln in lines if not LINE.match(ln)]
    assert notices == [
        "cdt: building the map of maze.png (not in the cache)",
        "cdt: SetInit for start (15, 15) (not in the cache)",
    ], err
    assert _stages("\n".join(ln for ln in lines if LINE.match(ln))) == [
        "reading maze.png",
        "tracing and simplifying free-space boundaries",
        "convex dissection",
        "point location",
        "SetInit",
        "writing the cache entry",
    ]
    code, _, err = run_cli(*args)
    assert code == 0 and err == "cdt: map and SetInit from the cache\n", err
    code, _, err = run_cli(*args, "-q")
    assert code == 0 and err == "", err


def test_pairs_shows_its_chunks_as_build_map_shows_stages(tmp_path, monkeypatch):
    """pairs' progress is build-map's: the map's load and each chunk of rows a timed stage,
    a goal outside free space said between them, nothing with -q."""
    monkeypatch.setenv("CDT_PROGRESS_SECONDS", "0")
    cdtmap = tmp_path / "maze.cdtmap"
    assert run_cli("build-map", MAZE, "-q", "-o", cdtmap)[0] == 0
    rows = tmp_path / "pairs.txt"
    rows.write_text("# start, goal\n15,15,25,15\n15,15,-5,-5\n25,15,15,25\n")
    code, out, err = run_cli("pairs", cdtmap, "--pairs", rows)
    assert code == 4 and len(out.splitlines()) == 3, err
    lines = err.strip().splitlines()
    notices = [ln for ln in lines if not LINE.match(ln)]
    assert len(notices) == 1 and "(-5, -5)" in notices[0], err
    assert _stages("\n".join(ln for ln in lines if LINE.match(ln))) == [
        "loading maze.cdtmap",
        "pairs 1-3 of 4 lines",
    ]
    code, out, err = run_cli("pairs", cdtmap, "--pairs", rows, "-q")
    assert code == 4 and err == "", err


def test_quick_stages_are_not_shown():
    stream = io.StringIO()
    with Stages(stream=stream, live=False) as progress:
        progress.threshold = 0.5
        progress("quick")
        progress("also quick")
    assert stream.getvalue() == ""
    with Stages(stream=stream, live=False) as progress:
        progress.threshold = 0.05
        progress("slow")
        time.sleep(0.1)
        progress("quick")
    assert _stages(stream.getvalue()) == ["slow"]


def test_a_terminal_gets_a_live_line_that_an_error_clears():
    stream = io.StringIO()
    with Stages(stream=stream, live=True) as progress:
        progress.threshold = 0.0
        progress("slow stage")
        time.sleep(0.5)
    text = stream.getvalue()
    redraws = text.split("\r\033[K")
    assert len(redraws) > 2 and all("slow stage ... " in r for r in redraws[1:-1]), text
    assert re.search(r"cdt: \[ *=== *\] slow stage", text), text
    assert _stages(redraws[-1]) == ["slow stage"]  # the final line stays, with its time
    stream = io.StringIO()
    with pytest.raises(RuntimeError), Stages(stream=stream, live=True) as progress:
        progress.threshold = 0.0
        progress("failing stage")
        time.sleep(0.3)
        raise RuntimeError
    assert stream.getvalue().endswith("\r\033[K")  # cleared: the error message starts a line
