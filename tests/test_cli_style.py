"""One command line: the same help and error style everywhere, and exit codes a script can use.

Every subcommand's --help is plain (no boxes, no flag shown as taking a <bool>), every bad
option is the usage line then one ``cdt: error:`` line with exit 2; the exit-code table
(0 answered and reachable, 3 some unreachable, 4 some goal not in free space, 2 bad input) is
checked command by command; goals from a pipe are answered line by line; the query path loads
no OpenCV, shapely, numba or pydantic.
"""

from __future__ import annotations

import csv
import io
import json
import select
import subprocess
from pathlib import Path

import pytest
from cli_run import CDT, error_line, run_cli
from rooms_map import write_rooms

from cdt_cli import __version__
from cdt_cli.cli import COMMANDS

REPO = Path(__file__).resolve().parents[1]
SUBCOMMANDS = [*COMMANDS, "cache", "cache list", "cache clear"]
BOX = set("─│╭╮╰╯┌┐└┘━┃")

FREE, OTHER_ROOM, IN_BOX, OUTSIDE = ("5", "5"), ("50", "20"), ("18", "15"), ("-5", "3")


@pytest.fixture(scope="module")
def rooms(tmp_path_factory) -> Path:
    """A 60x40 map: a room with a box obstacle and a walled-off second room; start (5, 17)."""
    d = write_rooms(tmp_path_factory.mktemp("style"))
    assert run_cli("build-map", d / "rooms.png", "-o", d / "m.cdtmap", "--simplify", "0")[0] == 0
    assert run_cli("set-init", d / "m.cdtmap", "--start", "5", "17", "-o", d / "m.cdtinit")[0] == 0
    return d


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_help_is_plain_and_names_the_command(sub):
    code, out, err = run_cli(*sub.split(), "--help")
    assert code == 0 and not err, err
    assert out.startswith(f"Usage: cdt {sub}"), out
    assert not BOX & set(out), out
    assert "<bool>" not in out and "[default: False]" not in out and "no-snap" not in out


@pytest.mark.parametrize("sub", SUBCOMMANDS)
def test_a_bad_option_is_the_usage_then_one_error_line(sub):
    code, out, err = run_cli(*sub.split(), "--no-such-option")
    line = error_line(code, err)
    assert "--no-such-option" in line and not out
    assert err.startswith(f"Usage: cdt {sub}"), err


def test_top_level_help_version_and_unknown_command():
    code, out, _ = run_cli("--version")
    assert code == 0 and out.strip() == f"cdt {__version__}"
    code, out, _ = run_cli("--help")
    assert code == 0 and all(name in out for name in COMMANDS) and not BOX & set(out)
    assert "No such command" in error_line(*run_cli("no-such-command")[::2])
    for group in ((), ("cache",)):  # a group given no command shows its help
        code, out, err = run_cli(*group)
        assert code == 0 and out.startswith(f"Usage: cdt {' '.join(group)}".rstrip()) and not err


def test_a_point_option_cut_short_says_so(rooms):
    code, _, err = run_cli("set-init", rooms / "m.cdtmap", "--start", "1", "-o", "x.cdtinit")
    line = error_line(code, err)
    assert "--start" in line and "-o is an option" in line and "Missing" not in line
    code, _, err = run_cli("set-init", rooms / "m.cdtmap", "-o", rooms / "x.cdtinit")
    assert "Missing option '--start'" in error_line(code, err)
    code, _, err = run_cli("get-goal", rooms / "m.cdtinit", "--goal", "1")
    assert "--goal" in error_line(code, err)


@pytest.mark.parametrize(
    "argv",
    [
        ("get-goal", "m.cdtinit", "--goal", "8"),
        ("set-init", "m.cdtmap", "-o", "x.cdtinit", "--start", "8"),
        ("plan", "rooms.png", "--start", "5", "17", "--goal", "8"),
        ("render", "m.cdtmap", "-o", "x.png", "--window", "0", "0", "9"),
    ],
    ids=lambda a: a[0],
)
def test_an_option_given_too_few_values_shows_the_usage_line(rooms, argv):
    """The parser's own errors (no context attached) show the usage line too."""
    code, out, err = run_cli(
        *(rooms / a if a.endswith(("cdtinit", "cdtmap", "png")) else a for a in argv)
    )
    line = error_line(code, err)
    assert err.startswith(f"Usage: cdt {argv[0]} ") and not out, err
    assert "requires" in line and line.endswith(f"(see cdt {argv[0]} --help)"), line


def test_plan_has_the_build_options_of_build_map():
    def options(sub):
        text = run_cli(sub, "--help")[1]
        return {w.rstrip(",") for w in text.split() if w.startswith("--")}

    build = options("build-map") - {"--output", "--json", "--quiet"}
    assert build <= options("plan"), build - options("plan")
    assert {"--method", "--max-pixels", "--format", "--negate"} <= options("plan")
    assert "--json" not in options("plan")  # --json is a summary elsewhere: plan's is hidden
    text = run_cli("plan", "--help")[1]
    for opt in ("--occupied-thresh", "--free-thresh", "--negate / --no-negate"):
        line = next(x for x in text.splitlines() if x.strip().startswith(opt))
        assert len(line.split(maxsplit=2)) > 2, f"{opt} has no help"


def test_plan_json_still_means_format_json(rooms, tmp_path):
    base = ("plan", rooms / "rooms.png", "--start", "5", "17", "--goal", "30", "5", "-q")
    base += ("--cache-dir", tmp_path / "cache")
    old = run_cli(*base, "--json")
    assert old[0] == 0 and old[:2] == run_cli(*base, "--format", "json")[:2]
    assert json.loads(old[1])


def _goals(*points) -> list[str]:
    return [a for p in points for a in ("--goal", *p)]


@pytest.mark.parametrize(
    "points, code",
    [
        ((FREE,), 0),
        ((FREE, OTHER_ROOM), 3),
        ((FREE, IN_BOX), 4),
        ((OUTSIDE,), 4),
        ((OTHER_ROOM, IN_BOX), 4),
    ],
)
def test_exit_codes_of_get_goal_and_plan(rooms, points, code):
    got = run_cli("get-goal", rooms / "m.cdtinit", *_goals(*points), "--format", "jsonl")
    assert got[0] == code, got[2]
    assert len(got[1].splitlines()) == len(points)  # the other goals are still answered
    cache = ("--cache-dir", rooms / "cache")
    got = run_cli(
        "plan",
        rooms / "rooms.png",
        "--simplify",
        "0",
        "--start",
        "5",
        "17",
        *cache,
        *_goals(*points),
        "-q",
    )
    assert got[0] == code, got[2]


def test_exit_codes_of_pairs(rooms):
    def pairs(*lines):
        text = "".join(f"5,17,{x},{y}\n" for x, y in lines)
        return run_cli("pairs", rooms / "m.cdtmap", "--pairs", "-", "--jobs", "1", stdin=text)

    assert pairs(FREE)[0] == 0
    assert pairs(FREE, OTHER_ROOM)[0] == 3
    assert pairs(FREE, IN_BOX)[0] == 4
    assert pairs(OTHER_ROOM, OUTSIDE)[0] == 4
    assert error_line(*pairs(("1", "x"))[::2]).startswith("cdt: error: -:1:")


@pytest.mark.parametrize(
    "args",
    [
        ("get-goal", "missing.cdtinit", "--goal", "1", "1"),
        ("plan", "missing.png", "--start", "1", "1", "--goal", "1", "1"),
        ("pairs", "missing.cdtmap", "--pairs", "-"),
        ("build-map", "missing.png", "-o", "x.cdtmap"),
        ("set-init", "missing.cdtmap", "--start", "1", "1", "-o", "x.cdtinit"),
        ("info", "missing.cdtmap"),
        ("export", "missing.cdtmap", "-o", "x.geojson"),
        ("render", "missing.cdtmap", "-o", "x.png"),
        ("distance-field", "missing.cdtinit", "-o", "x.npy"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(*args)
    assert error_line(code, err) == err.strip()  # a run-time error has no usage line


def test_every_format_says_why_a_goal_has_no_path(rooms):
    base = ("get-goal", rooms / "m.cdtinit", *_goals(FREE, OTHER_ROOM, OUTSIDE, IN_BOX))
    code, out, err = run_cli(*base, "--format", "csv", "--encoding")
    assert code == 4 and len(err.strip().splitlines()) == 2
    rows = list(csv.DictReader(io.StringIO(out)))
    assert [r["error"] for r in rows[:2]] == ["", "unreachable"]
    assert "outside the map" in rows[2]["error"] and "obstacle" in rows[3]["error"]
    assert rows[0]["encoding"] and rows[0]["turns"] and not rows[1]["encoding"]
    code, out, err = run_cli(*base, "--format", "jsonl", "-q")
    assert code == 4 and err == ""  # -q: no per-goal messages, the rows still say why
    rows = [json.loads(x) for x in out.splitlines()]
    assert rows[0]["turns"] == len(rows[0]["path"]) - 2 and rows[1]["turns"] is None
    assert "error" not in rows[1] and not rows[1]["reachable"]
    assert "outside the map" in rows[2]["error"] and "obstacle" in rows[3]["error"]
    code, out, _ = run_cli(*base, "--format", "geojson", "-q")
    props = [f["properties"] for f in json.loads(out)["features"]]
    assert props[0]["turns"] == rows[0]["turns"] and "error" in props[2]


def test_a_bad_line_late_in_a_file_comes_after_the_answers_before_it(rooms):
    goals = rooms / "goals.txt"
    goals.write_text("5 5\n# comment\n6,6\n7 7\n8 eight\n9 9\n")
    code, out, err = run_cli("get-goal", rooms / "m.cdtinit", "--goals", goals, "--format", "jsonl")
    line = error_line(code, err)
    assert line.startswith(f"cdt: error: {goals}:5:"), line
    assert [json.loads(x)["goal"] for x in out.splitlines()] == [[5, 5], [6, 6], [7, 7]]


def test_goals_from_a_pipe_are_answered_line_by_line(rooms):
    """Each answer comes out before the next goal is written: a query pipe."""
    cmd = [*CDT, "get-goal", str(rooms / "m.cdtinit"), "--goals", "-"]
    p = subprocess.Popen([*cmd, "--format", "jsonl"], stdin=subprocess.PIPE, stdout=subprocess.PIPE)
    try:
        for x in (5, 6, 7):
            p.stdin.write(f"{x} {x}\n".encode())
            p.stdin.flush()
            ready, _, _ = select.select([p.stdout], [], [], 120)
            assert ready, "no answer while stdin stays open"
            assert json.loads(p.stdout.readline())["goal"] == [x, x]
        p.stdin.close()
        assert p.wait(60) == 0
    finally:
        p.kill()
        p.wait()


def test_a_closed_output_pipe_ends_quietly_with_exit_0(rooms):
    """``cdt get-goal ... | head -1``: the reader leaves early; no error, no traceback."""
    goals = rooms / "many.txt"
    goals.write_text("5 5\n" * 200_000)
    cmd = [*CDT, "get-goal", str(rooms / "m.cdtinit")]
    p = subprocess.Popen(
        [*cmd, "--goals", str(goals), "--format", "csv"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert p.stdout.readline().startswith(b"goal_x,")
    p.stdout.close()
    assert p.wait(120) == 0
    assert p.stderr.read() == b""


def test_the_csv_encoding_is_what_in_class_takes(rooms):
    base = ("get-goal", rooms / "m.cdtinit", "--goal", "30", "5", "--format", "csv")
    code, out, _ = run_cli(*base, "--encoding")
    (row,) = csv.DictReader(io.StringIO(out))
    assert code == 0 and "," in row["encoding"]
    code, out, err = run_cli(*base, "--in-class", row["encoding"])
    (again,) = csv.DictReader(io.StringIO(out))
    assert code == 0, err
    assert float(again["length"]) == pytest.approx(float(row["length"]), rel=1e-12)
    assert again["encoding"] == row["encoding"]


@pytest.mark.parametrize("group", [(), ("cache",)])
def test_the_command_list_says_each_command_whole(group):
    """``cdt --help`` lists every command on one line that is not cut short ('...')."""
    code, out, _ = run_cli(*group, "--help")
    listed = out.split("Commands:")[1].strip().splitlines()
    assert code == 0 and len(listed) == (len(COMMANDS) + 1 if not group else 2), out
    assert not [line for line in listed if line.endswith("...")], out
