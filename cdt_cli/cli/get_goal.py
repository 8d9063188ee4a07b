"""cdt get-goal: optimal paths to goals, answered from a .cdtinit file (GetGoal).

Goals stream from --goal options, a file or stdin in chunks, so any number can be answered in
bounded memory. Exit code 0: all reachable; 3: some unreachable; 2: some goal not free.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator
from enum import Enum
from pathlib import Path

from cdt_cli.cli.options import (
    ArgParser,
    add_goal_option,
    check_goals_source,
    goal_lines,
    parse_goal_line,
    parse_point,
)
from cdt_cli.errors import CdtError

CHUNK = 65536


class Format(str, Enum):
    text = "text"
    json = "json"
    jsonl = "jsonl"
    csv = "csv"
    geojson = "geojson"


def _goals(goal: list[list[str]], goals_file: str | None) -> Iterator[tuple[float, float]]:
    for g in goal:
        yield parse_point(g, "--goal")
    if goals_file is not None:
        for where, n, text in goal_lines(goals_file):
            yield parse_goal_line(where, n, text)


def _chunks(it: Iterator, size: int) -> Iterator[list]:
    """Lists of up to ``size`` items; on a bad goal, the goals before it come first."""
    chunk = []
    try:
        for item in it:
            chunk.append(item)
            if len(chunk) == size:
                yield chunk
                chunk = []
    except CdtError:
        if chunk:
            yield chunk
        raise
    if chunk:
        yield chunk


def _fmt(v: float) -> str:
    return f"{v:.10g}"


class _Writer:
    """Writes results in one format, streaming (json and geojson wrap them in one document)."""

    def __init__(self, fmt: Format, lead: tuple[str, ...] = ()) -> None:
        """``lead``: fields written before the goal: "start" (a point), "source" (an index)."""
        out = sys.stdout
        self.fmt, self.out, self.n, self.lead = fmt, out, 0, lead
        if fmt is Format.csv:
            head = "".join("start_x,start_y," if k == "start" else f"{k}," for k in lead)
            out.write(head + "goal_x,goal_y,reachable,length,turns,path\n")
        elif fmt is Format.json:
            out.write("[")
        elif fmt is Format.geojson:
            out.write('{"type": "FeatureCollection", "features": [')

    def write(self, d: dict, turns: int) -> None:
        f, out = self.fmt, self.out
        sep = ",\n" if self.n else "\n"
        self.n += 1
        if f is Format.jsonl:
            out.write(json.dumps(d) + "\n")
        elif f is Format.json:
            out.write(sep + json.dumps(d))
        elif f is Format.geojson:
            props = {k: v for k, v in d.items() if k != "path"}
            geom = {"type": "LineString", "coordinates": d["path"]} if d["path"] else None
            out.write(sep + json.dumps({"type": "Feature", "geometry": geom, "properties": props}))
        elif f is Format.csv:
            path = ";".join(f"{_fmt(x)} {_fmt(y)}" for x, y in d["path"] or [])
            length = "" if d["length"] is None else _fmt(d["length"])
            gx, gy = d["goal"]
            out.write(
                f"{self._lead_csv(d)}{_fmt(gx)},{_fmt(gy)},{str(d['reachable']).lower()},{length},"
                f"{turns if d['reachable'] else ''},{path}\n"
            )
        else:
            gx, gy = d["goal"]
            head = f"{self._lead_text(d)}goal ({_fmt(gx)}, {_fmt(gy)})"
            if "error" in d:
                out.write(f"{head}: not answered: {d['error']}\n")
            elif not d["reachable"]:
                out.write(f"{head}: unreachable from the start\n")
            else:
                pts = " -> ".join(f"({_fmt(x)}, {_fmt(y)})" for x, y in d["path"])
                out.write(
                    f"{head}: length {d['length']:.6f}, {turns} turn"
                    f"{'' if turns == 1 else 's'}\n  {pts}\n"
                )
            if "snapped_from" in d:
                sx, sy = d["snapped_from"]
                out.write(f"  (snapped from ({_fmt(sx)}, {_fmt(sy)}))\n")
            if "encoding" in d:
                out.write(f"  cells: {' '.join(map(str, d['encoding']))}\n")

    def _lead_csv(self, d: dict) -> str:
        cells = []
        for k in self.lead:
            v = d.get(k)
            if k == "start":
                cells.append(f"{_fmt(v[0])},{_fmt(v[1])}")
            else:
                cells.append("" if v is None else str(v))
        return "".join(c + "," for c in cells)

    def _lead_text(self, d: dict) -> str:
        s = d.get("start")
        text = f"start ({_fmt(s[0])}, {_fmt(s[1])}) " if "start" in self.lead and s else ""
        if "source" in self.lead and d.get("source") is not None:
            text += f"[source {d['source']}] "
        return text

    def close(self, complete: bool = True) -> None:
        """End the document; after an error it stays open, so that no parser takes what was
        answered before the error for the whole answer."""
        if not complete:
            self.out.flush()
            return
        if self.fmt is Format.json:
            self.out.write("\n]\n")
        elif self.fmt is Format.geojson:
            self.out.write("\n]}\n")
        self.out.flush()


class Outcome:
    """Tallies answers for the exit code: 2 if some goal was not answered (its error is
    printed), else 3 if some goal is unreachable, else 0."""

    def __init__(self) -> None:
        self.bad = self.unreachable = 0

    def note(self, r) -> None:
        if r.error:
            self.bad += 1
            print(f"cdt: {r.error}", file=sys.stderr)
        elif not r.reachable:
            self.unreachable += 1

    def exit(self) -> None:
        if self.bad:
            sys.exit(2)
        if self.unreachable:
            sys.exit(3)


HELP = """Answer the globally optimal path to each goal (GetGoal).

Exit code 0: every goal reachable; 3: some goal unreachable (the others are answered);
2: bad input, e.g. a goal outside the map or inside an obstacle."""


def add_goal_arguments(p) -> None:
    """The goal and output options, shared with ``cdt plan``."""
    add_goal_option(p, "A goal point, in the map's frame (repeatable).")
    p.add_argument(
        "--goals",
        dest="goals_file",
        metavar="FILE|-",
        help="Goals, one 'x,y' or 'x y' per line ('#' comments), or - for stdin.",
    )
    p.add_argument(
        "--format",
        dest="fmt",
        choices=[f.value for f in Format],
        default="text",
        help="Output format (default: text).",
    )
    p.add_argument(
        "--encoding",
        action="store_true",
        help="Add each path's CDT encoding (its sequence of cells).",
    )
    p.add_argument(
        "--snap",
        action="store_true",
        help="Move goals outside free space to the nearest free point (and say so).",
    )


def parser() -> argparse.ArgumentParser:
    p = ArgParser("cdt get-goal", HELP)
    p.add_argument("init_file", metavar="INIT", type=Path, help="A .cdtinit file from set-init.")
    add_goal_arguments(p)
    p.add_argument(
        "--map", dest="map_file", type=Path, help="The .cdtmap, if it has moved since set-init."
    )
    cls = p.add_mutually_exclusive_group()
    cls.add_argument(
        "--in-class",
        metavar="ENC",
        help="The shortest path homotopic to this encoding (cells joined by commas, as "
        "--encoding prints them).",
    )
    cls.add_argument(
        "--alternatives",
        type=int,
        metavar="K",
        help="Up to K pairwise non-homotopic shortest paths per goal, shortest first.",
    )
    return p


def main(argv: list[str]) -> None:
    """Run ``cdt get-goal`` with its arguments (parsed here: --goal X Y repeats)."""
    a = parser().parse_args(argv)
    if a.in_class is not None or a.alternatives is not None:
        classes(a)
        return
    get_goal(a.init_file, a.goal, a.goals_file, a.fmt, a.encoding, a.map_file, a.snap)


def classes(a: argparse.Namespace) -> None:
    """``--in-class`` / ``--alternatives``: rows per homotopy class (cli/homotopy.py)."""
    from cdt_cli.api import load_init
    from cdt_cli.cli.homotopy import write_classes

    if a.alternatives is not None and a.alternatives < 1:
        raise CdtError(f"--alternatives must be at least 1, got {a.alternatives}")
    goals = list(_goals(a.goal, a.goals_file))
    if not goals:
        raise CdtError("no goals: give --goal X Y or --goals FILE")
    init = load_init(a.init_file, map_path=a.map_file)
    writer = _Writer(Format(a.fmt), lead=("rank",) if a.alternatives else ())
    outcome = Outcome()
    complete = False
    try:
        write_classes(init, goals, a.in_class, a.alternatives, writer, outcome)
        complete = True
    finally:
        writer.close(complete)
    outcome.exit()


def get_goal(
    init_file: Path,
    goal: list[list[str]],
    goals_file: str | None,
    fmt: str,
    encoding: bool,
    map_file: Path | None,
    snap: bool,
) -> None:
    """GetGoal for every goal given, streamed to stdout in the chosen format."""
    from cdt_cli.api import load_init

    if not goal and goals_file is None:
        raise CdtError("no goals: give --goal X Y or --goals FILE")
    if goals_file is not None:
        check_goals_source(goals_file)
    init = load_init(init_file, map_path=map_file)
    several = len(init.starts) > 1  # answers name their nearest start
    writer = _Writer(Format(fmt), lead=("source",) if several else ())
    outcome = Outcome()
    complete = False
    try:
        for chunk in _chunks(_goals(goal, goals_file), CHUNK):
            for r in init.get_goals(chunk, snap=snap):
                d = r.to_json()
                if several:
                    d["source"] = init.source_of(r)
                if encoding and r.path is not None:
                    d["encoding"] = init.encoding(r)
                outcome.note(r)
                writer.write(d, r.turns)
        complete = True
    finally:
        writer.close(complete)
    outcome.exit()
