"""The command line's options: declared once and taken the same way by every command.

typer is used through its public API (no private module, no option class changed at run
time), every number is read by the strict parser, the goal-answering commands (get-goal,
path, plan, pairs) take the same goal options with the same help, and each of those options
does what it says on each of them: plan's repeated --start is set-init's multi-source init,
pairs --snap moves a start out of an obstacle, -o writes what stdout would have shown. Every
usage error, whatever its kind, prints the usage line first.
"""

from __future__ import annotations

import ast
import json
import re
from pathlib import Path

import click
import pytest
from cli_run import error_line, run_cli
from rooms_map import write_rooms

import cdt_cli
from cdt_cli.cli import build_app
from cdt_cli.cli.params import NUMBER, WHOLE, Numbers

CLI = Path(cdt_cli.__file__).resolve().parent / "cli"
GOAL_COMMANDS = ("get-goal", "path", "plan", "pairs")
#: options every goal-answering command takes, with one help text
SHARED = ("--format", "--encoding", "--snap", "--quiet", "--output")


@pytest.fixture(scope="module")
def rooms(tmp_path_factory) -> Path:
    """60x40: a room with a box obstacle (x 15..22, y 10..25) and a walled-off second room."""
    d = write_rooms(tmp_path_factory.mktemp("options"))
    assert run_cli("build-map", d / "rooms.png", "-o", d / "m.cdtmap", "-q")[0] == 0
    assert run_cli("set-init", d / "m.cdtmap", "--start", "5", "17", "-o", d / "m.cdtinit")[0] == 0
    return d


def _commands(group: click.Group, prefix: str = "") -> dict[str, click.Command]:
    found = {}
    ctx = click.Context(group)
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        if isinstance(command, click.Group):
            found.update(_commands(command, f"{prefix}{name} "))
        else:
            found[f"{prefix}{name}"] = command
    return found


COMMANDS = _commands(build_app())


def test_typer_is_used_through_its_public_api():
    for path in CLI.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for name in names:
                assert not name.startswith(("typer._", "typer.core", "click._")), (path, name)
            if isinstance(node, ast.Attribute):
                assert node.attr != "__class__", f"{path.name}: a class is swapped at run time"
            if isinstance(node, ast.keyword):
                assert node.arg != "cls", f"{path.name}: a command class of its own"
    for command in COMMANDS.values():  # the classes typer makes, untouched
        assert type(command).__module__.startswith("typer"), command
        for p in command.params:
            assert type(p).__module__.startswith("typer"), (command.name, p.name)


def test_every_number_is_read_by_the_strict_parser():
    for name, command in COMMANDS.items():
        for p in command.params:
            if isinstance(p.type, click.types.FloatParamType | click.types.IntParamType):
                raise AssertionError(f"{name} {p.opts}: click's lenient {p.type.name}")
            if p.metavar in ("X Y", "X0 Y0 X1 Y1"):
                assert isinstance(p.type, Numbers) and p.nargs == p.type.arity, (name, p.opts)
    types = {p.type for c in COMMANDS.values() for p in c.params}
    assert {NUMBER, WHOLE} <= types


@pytest.mark.parametrize("value", ["inf", "-inf", "nan", "1e400", "1_0", "0x10", " 5"])
def test_non_finite_or_odd_numbers_are_refused_as_option_values_and_points(rooms, value):
    line = error_line(
        *run_cli("build-map", rooms / "rooms.png", "-o", "x.cdtmap", "--inflate", value)[::2]
    )
    assert "--inflate" in line
    line = error_line(*run_cli("get-goal", rooms / "m.cdtinit", "--goal", "5", value)[::2])
    assert "--goal" in line


def test_a_negative_coordinate_is_a_value_not_an_option(rooms):
    code, out, err = run_cli("get-goal", rooms / "m.cdtinit", "--goal", "5", "-5e6", "-q")
    assert code == 4 and "outside the map" in out, (out, err)
    code, out, err = run_cli("path", rooms / "m.cdtmap", "--start", "5", "17", "--goal", "-5", "3")
    assert code == 4 and "outside the map" in out, (out, err)


def _option_help(command: str) -> dict[str, str]:
    """--option -> its help text, from ``cdt COMMAND --help`` (names and help are two columns
    at least two spaces apart; a long name has its help on the lines below)."""
    text = run_cli(command, "--help")[1].split("Options:", 1)[1]
    found, name = {}, None
    for line in text.splitlines():
        columns = re.split(r"\s{2,}", line.strip(), maxsplit=1)
        if line.startswith("  -"):
            name = next(w.rstrip(",") for w in columns[0].split() if w.startswith("--"))
            found[name] = columns[1] if len(columns) > 1 else ""
        elif name is not None:
            found[name] = f"{found[name]} {line.strip()}".strip()
    return found


def test_the_goal_commands_take_the_same_goal_options_with_one_help():
    helps = {c: _option_help(c) for c in GOAL_COMMANDS}
    for option in SHARED:
        texts = {c: h.get(option) for c, h in helps.items()}
        assert None not in texts.values(), f"{option} missing: {texts}"
        # one declaration: the same help everywhere (the default shown may differ)
        assert len({t.split("[default")[0] for t in texts.values()}) == 1, texts
    for c in ("get-goal", "path", "plan"):
        assert "--goal" in helps[c] and "--goals" in helps[c], c
    assert helps["path"]["--start"] != helps["plan"]["--start"]  # plan's repeats
    assert "repeat" in helps["plan"]["--start"] and "repeat" in _option_help("set-init")["--start"]
    assert "--map" in helps["get-goal"]


def test_plan_with_two_starts_is_set_init_with_two_starts_then_get_goal(rooms, tmp_path):
    starts = ("--start", "5", "17", "--start", "30", "5")
    goals = ("--goal", "35", "30", "--goal", "10", "35", "--goal", "50", "20", "--format", "jsonl")
    init = tmp_path / "two.cdtinit"
    assert run_cli("set-init", rooms / "m.cdtmap", *starts, "-o", init, "-q")[0] == 0
    expected = run_cli("get-goal", init, *goals)
    got = run_cli("plan", rooms / "rooms.png", *starts, *goals, "--cache-dir", tmp_path / "c", "-q")
    assert got[:2] == expected[:2] and got[0] == 3  # (50, 20) is in the walled-off room
    rows = [json.loads(line) for line in got[1].splitlines()]
    assert [r["source"] for r in rows] == [1, 0, None]
    again = run_cli("plan", rooms / "rooms.png", *starts, *goals, "--cache-dir", tmp_path / "c")
    assert again[:2] == expected[:2] and "from the cache" in again[2]
    one = run_cli("plan", rooms / "rooms.png", *starts[:3], *goals, "--cache-dir", tmp_path / "c")
    assert one[1] != got[1]  # another start, another entry: no source field, other paths
    assert "source" not in one[1]


def _pairs(rooms, tmp_path, rows: str, *args: str):
    file = tmp_path / "pairs.txt"
    file.write_text(rows)
    code, out, err = run_cli("pairs", rooms / "m.cdtmap", "--pairs", file, "--jobs", "1", *args)
    return code, [json.loads(line) for line in out.splitlines()], err


def test_pairs_snap_moves_a_start_inside_an_obstacle(rooms, tmp_path):
    rows = "18 15 30 5\n5 17 18 14\n5 17 30 5\n"
    code, plain, _ = _pairs(rooms, tmp_path, rows)
    assert code == 4 and "inside an obstacle" in plain[0]["error"] and not plain[1]["reachable"]
    code, snapped, err = _pairs(rooms, tmp_path, rows, "--snap")
    assert code == 0, err
    first, second, third = snapped
    assert first["reachable"] and first["start_snapped_from"] == [18.0, 15.0]
    assert first["start"] != [18.0, 15.0] and first["path"][0] == first["start"]
    assert second["reachable"] and second["snapped_from"] == [18.0, 14.0]
    assert "snapped_from" not in third and "start_snapped_from" not in third
    assert third == plain[2]  # a free pair is answered as without --snap
    # the snapped start is a start like any other: path from it gives the same answer
    sx, sy = map(str, first["start"])
    code, out, _ = run_cli(
        "path", rooms / "m.cdtmap", "--start", sx, sy, "--goal", "30", "5", "--format", "jsonl"
    )
    assert json.loads(out)["length"] == first["length"]
    # get-goal's --snap says the same of a goal
    code, out, _ = run_cli(
        "get-goal", rooms / "m.cdtinit", "--goal", "18", "14", "--snap", "--format", "jsonl"
    )
    assert json.loads(out)["snapped_from"] == second["snapped_from"]
    assert json.loads(out)["length"] == second["length"]


def test_pairs_encoding_is_the_encoding_path_and_get_goal_give(rooms, tmp_path):
    code, rows, err = _pairs(rooms, tmp_path, "5 17 30 5\n5 17 35 30\n", "--encoding")
    assert code == 0, err
    for r in rows:
        gx, gy = map(str, r["goal"])
        got = run_cli(
            "get-goal", rooms / "m.cdtinit", "--goal", gx, gy, "--encoding", "--format", "jsonl"
        )
        assert json.loads(got[1])["encoding"] == r["encoding"]
    code, out, _ = run_cli(
        "pairs",
        rooms / "m.cdtmap",
        "--pairs",
        tmp_path / "pairs.txt",
        "--encoding",
        "--format",
        "csv",
        "--jobs",
        "1",
    )
    assert out.splitlines()[0].endswith(",encoding,error"), out


def _goal_args(command, rooms, tmp_path):
    """The command's answers to two goals from (5, 17), with no --format (pairs reads stdin)."""
    goals = ("--goal", "30", "5", "--goal", "35", "30")
    return {
        "get-goal": ("get-goal", rooms / "m.cdtinit", *goals),
        "path": ("path", rooms / "m.cdtmap", "--start", "5", "17", *goals),
        "plan": (
            "plan",
            rooms / "rooms.png",
            "--start",
            "5",
            "17",
            *goals,
            "--cache-dir",
            tmp_path / "c",
            "-q",
        ),
        "pairs": ("pairs", rooms / "m.cdtmap", "--pairs", "-", "--jobs", "1"),
    }[command]


PAIRS_STDIN = "5 17 30 5\n5 17 35 30\n"
DEFAULT_FORMAT = {"get-goal": "text", "path": "text", "plan": "text", "pairs": "jsonl"}


@pytest.mark.parametrize("command", GOAL_COMMANDS)
def test_output_file_holds_what_stdout_would(rooms, tmp_path, command):
    args = (*_goal_args(command, rooms, tmp_path), "--format", "csv")
    expected = run_cli(*args, stdin=PAIRS_STDIN)
    assert expected[0] == 0 and expected[1], expected
    out = tmp_path / "answers.csv"
    code, stdout, _ = run_cli(*args, "-o", out, stdin=PAIRS_STDIN)
    assert code == 0 and stdout == "" and out.read_text() == expected[1]
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == ["answers.csv"]


@pytest.mark.parametrize("command", GOAL_COMMANDS)
@pytest.mark.parametrize(
    ("name", "fmt"),
    [
        ("a.csv", "csv"),
        ("a.JSON", "json"),
        ("a.jsonl", "jsonl"),
        ("a.ndjson", "jsonl"),
        ("a.geojson", "geojson"),
        ("a.txt", "text"),
        ("a.out", None),
    ],
)
def test_output_file_extension_names_the_format(rooms, tmp_path, command, name, fmt):
    args = _goal_args(command, rooms, tmp_path)
    fmt = fmt or DEFAULT_FORMAT[command]  # an extension that names no format: the default
    code, expected, err = run_cli(*args, "--format", fmt, stdin=PAIRS_STDIN)
    assert code == 0 and expected, err
    out = tmp_path / name
    code, stdout, err = run_cli(*args, "-o", out, stdin=PAIRS_STDIN)
    assert code == 0 and stdout == "", err
    assert out.read_text() == expected


@pytest.mark.parametrize("command", GOAL_COMMANDS)
def test_format_given_wins_over_the_output_extension(rooms, tmp_path, command):
    args = _goal_args(command, rooms, tmp_path)
    code, expected, _ = run_cli(*args, "--format", "jsonl", stdin=PAIRS_STDIN)
    assert code == 0 and expected.startswith("{")
    out = tmp_path / "answers.csv"
    code, _, err = run_cli(*args, "--format", "jsonl", "-o", out, stdin=PAIRS_STDIN)
    assert code == 0 and out.read_text() == expected, err


def test_output_file_is_not_written_when_a_goal_line_is_bad(rooms, tmp_path):
    goals = tmp_path / "goals.txt"
    goals.write_text("30 5\n1 nan\n")
    out = tmp_path / "answers.txt"
    code, stdout, err = run_cli("get-goal", rooms / "m.cdtinit", "--goals", goals, "-o", out)
    assert "goals.txt:2" in error_line(code, err) and stdout == ""
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == ["goals.txt"]
    code, _, err = run_cli("get-goal", rooms / "m.cdtinit", "--goals", goals, "-o", goals)
    assert "not overwriting" in error_line(code, err) and goals.read_text() == "30 5\n1 nan\n"


def test_plan_json_is_format_json_with_a_deprecation_note(rooms, tmp_path):
    base = (
        "plan",
        rooms / "rooms.png",
        "--start",
        "5",
        "17",
        "--goal",
        "30",
        "5",
        "--goal",
        "35",
        "30",
        "--cache-dir",
        tmp_path / "c",
    )
    code, out, err = run_cli(*base, "--json")
    assert code == 0 and "deprecated" in err and "--format json" in err
    assert out == run_cli(*base, "--format", "json")[1] and json.loads(out)
    code, _, err = run_cli(*base, "--json", "-q")
    assert code == 0 and err == ""


def test_set_init_quiet_prints_nothing(rooms, tmp_path):
    args = ("set-init", rooms / "m.cdtmap", "--start", "5", "17", "--start", "30", "5")
    code, out, err = run_cli(*args, "-o", tmp_path / "i.cdtinit", "-q")
    assert (code, out, err) == (0, "", "")


#: one command line for every kind of usage error
USAGE_ERRORS = {
    "no such option": ("get-goal", "{init}", "--bogus"),
    "missing option": ("set-init", "{map}", "-o", "x.cdtinit"),
    "missing argument": ("build-map", "-o", "x.cdtmap"),
    "too few values": ("get-goal", "{init}", "--goal", "8"),
    "too few values at the end": ("plan", "{png}", "--goal", "1", "2", "--start", "8"),
    "option for a value": ("set-init", "{map}", "--start", "1", "-o", "x.cdtinit"),
    "not a number": ("path", "{map}", "--start", "a", "b", "--goal", "1", "2"),
    "non-finite point": ("render", "{map}", "-o", "x.png", "--window", "0", "0", "inf", "1"),
    "not a whole number": ("render", "{map}", "-o", "x.png", "--max-size", "1.5"),
    "not a finite number": ("distance-field", "{init}", "-o", "x.npy", "--scale", "nan"),
    "bad choice": ("pairs", "{map}", "--pairs", "-", "--format", "xml"),
    "options that exclude each other": (
        "get-goal",
        "{init}",
        "--goal",
        "1",
        "2",
        "--in-class",
        "1",
        "--alternatives",
        "2",
    ),
    "neither of two options": ("pairs", "{map}"),
    "no such command": ("no-such-command",),
    "extra argument": ("info", "{map}", "{init}"),
}


@pytest.mark.parametrize("case", USAGE_ERRORS)
def test_every_usage_error_shows_the_usage_line(rooms, case):
    files = {"init": rooms / "m.cdtinit", "map": rooms / "m.cdtmap", "png": rooms / "rooms.png"}
    argv = [str(a).format(**files) for a in USAGE_ERRORS[case]]
    code, out, err = run_cli(*argv)
    line = error_line(code, err)
    command = argv[0] if argv[0] in COMMANDS else ""
    usage = f"Usage: cdt {command}".rstrip()
    assert err.startswith(usage) and len(err.strip().splitlines()) == 2 and not out, err
    assert line.endswith(f"(see {f'cdt {command}'.rstrip()} --help)"), line
