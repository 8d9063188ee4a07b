"""cdt get-goal: optimal paths to goals, answered from a .cdtinit file (GetGoal).

Goals stream from --goal options, a file or stdin in chunks, so any number can be answered in
bounded memory; from a pipe or a terminal what has been read is answered (and flushed)
whenever no further line has arrived yet, so each line of a query pipe is answered at once. The
streaming contract: answers come out in input order, and a bad goal line stops the run (exit 2)
after the answers of every line before it have been written.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.cli.options import GoalLines, atomic_output, output_path, parse_goal_line
from cdt_cli.cli.params import (
    EXIT_CODES,
    WHOLE,
    AnswersFile,
    Encoding,
    Format,
    FormatOption,
    Goals,
    GoalsFile,
    InitArg,
    MapFile,
    QuietGoals,
    Snap,
    output_format,
    usage_error,
)
from cdt_cli.errors import CdtError

__all__ = ["Format", "GoalQuery", "Outcome", "answer", "check_goals", "get_goal", "write_answers"]

CHUNK = 65536


def _goals(goal: list, lines: GoalLines | None) -> Iterator[tuple[float, float]]:
    yield from goal
    if lines is not None:
        for where, n, text in lines:
            yield parse_goal_line(where, n, text)


def _chunks(it: Iterator, size: int, waiting: Callable[[], bool] | None = None) -> Iterator[list]:
    """Lists of up to ``size`` items, cut early when ``waiting()`` says no further item has
    arrived yet; on a bad goal, the goals before it come first."""
    chunk = []
    try:
        for item in it:
            chunk.append(item)
            if len(chunk) == size or (waiting is not None and waiting()):
                yield chunk
                chunk = []
    except CdtError:
        if chunk:
            yield chunk
        raise
    if chunk:
        yield chunk


def _fmt(v: float) -> str:
    """A number for people to read (text output): 12 significant digits, a hundredth of a
    millimetre at UTM (as ``errors.point_text``)."""
    return f"{v:.12g}"


def _exact(v: float) -> str:
    """A number for programs (CSV): the shortest text that reads back as the same float."""
    return repr(float(v))


class _Writer:
    """Writes results in one format, streaming (json and geojson wrap them in one document)."""

    def __init__(
        self, fmt: Format, lead: tuple[str, ...] = (), *, encoding: bool = False, out=None
    ) -> None:
        """``lead``: fields written before the goal: "start" (a point), "source" (an index),
        "rank"; ``encoding``: a CSV column for the cells of each path; ``out``: the text
        stream written to (standard output by default)."""
        out = sys.stdout if out is None else out
        self.fmt, self.out, self.n, self.lead = fmt, out, 0, lead
        self.encoding = encoding
        if fmt is Format.csv:
            head = "".join("start_x,start_y," if k == "start" else f"{k}," for k in lead)
            tail = ",encoding" if encoding else ""
            out.write(head + f"goal_x,goal_y,reachable,length,turns,path{tail},error\n")
        elif fmt is Format.json:
            out.write("[")
        elif fmt is Format.geojson:
            out.write('{"type": "FeatureCollection", "features": [')

    def write(self, d: dict, turns: int) -> None:
        """One answer; ``turns`` is added to the JSON formats' objects (null if no path)."""
        f, out = self.fmt, self.out
        sep = ",\n" if self.n else "\n"
        self.n += 1
        if f is not Format.text and f is not Format.csv:
            d = {**d, "turns": turns if d["path"] is not None else None}
        if f is Format.jsonl:
            out.write(json.dumps(d) + "\n")
        elif f is Format.json:
            out.write(sep + json.dumps(d))
        elif f is Format.geojson:
            props = {k: v for k, v in d.items() if k != "path"}
            geom = {"type": "LineString", "coordinates": d["path"]} if d["path"] else None
            out.write(sep + json.dumps({"type": "Feature", "geometry": geom, "properties": props}))
        elif f is Format.csv:
            path = ";".join(f"{_exact(x)} {_exact(y)}" for x, y in d["path"] or [])
            length = "" if d["length"] is None else _exact(d["length"])
            gx, gy = d["goal"]
            # cells joined by commas (quoted), as --in-class takes them
            cells = (
                _csv_text(",".join(map(str, d.get("encoding", ())))) + "," if self.encoding else ""
            )
            out.write(
                f"{self._lead_csv(d)}{_exact(gx)},{_exact(gy)},{str(d['reachable']).lower()},{length},"
                f"{turns if d['reachable'] else ''},{path},{cells}{_csv_text(_reason(d))}\n"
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
                    f"{head}: length {_fmt(d['length'])}, {turns} turn"
                    f"{'' if turns == 1 else 's'}\n  {pts}\n"
                )
            if "start_snapped_from" in d:
                sx, sy = d["start_snapped_from"]
                out.write(f"  (start snapped from ({_fmt(sx)}, {_fmt(sy)}))\n")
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
                cells.append(f"{_exact(v[0])},{_exact(v[1])}")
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


def _reason(d: dict) -> str:
    """Why a goal has no path: its error (not in free space), or that it is unreachable."""
    if "error" in d:
        return d["error"]
    return "" if d["reachable"] else "unreachable"


def _csv_text(text: str) -> str:
    return f'"{text.replace(chr(34), chr(34) * 2)}"' if any(c in text for c in ',"\n') else text


class Outcome:
    """Tallies answers for the exit code (EXIT_CODES) and, unless quiet, says on stderr why a
    goal was not answered (through ``say``: a progress line's note, so as not to break it),
    each reason once (the rows of one start that is not free, or over ``budget``, all give
    the same). ``budget``: the error of a SetInit stopped by its pieces budget, which is no
    fault of a goal's (exit 2, as set-init's)."""

    def __init__(
        self,
        quiet: bool = False,
        say: Callable[[str], None] | None = None,
        budget: str | None = None,
    ) -> None:
        self.bad = self.unreachable = self.over_budget = 0
        self.quiet = quiet
        self.say = say if say is not None else lambda line: print(line, file=sys.stderr)
        self.budget = budget
        self.said: set[str] = set()

    def note(self, r) -> None:
        if r.error:
            if r.error == self.budget:
                self.over_budget += 1
            else:
                self.bad += 1
            if not self.quiet and r.error not in self.said:
                self.said.add(r.error)
                self.say(f"cdt: {r.error}")
        elif not r.reachable:
            self.unreachable += 1

    def exit(self) -> None:
        if self.over_budget:
            sys.exit(BAD_INPUT)
        if self.bad:
            sys.exit(NOT_FREE)
        if self.unreachable:
            sys.exit(UNREACHABLE)


BAD_INPUT, UNREACHABLE, NOT_FREE = 2, 3, 4

HELP = f"""Answer the globally optimal path to each goal (GetGoal).

Each answer says why a goal has no path: the 'error' of a goal outside free space (in CSV the
error column, which says 'unreachable' for a goal in another component).

{EXIT_CODES}"""


@dataclass(frozen=True)
class GoalQuery:
    """The goal options' values, as get-goal, path and plan take them (cli.params)."""

    goal: list
    goals_file: str | None = None
    fmt: Format = Format.text
    encoding: bool = False
    snap: bool = False
    quiet: bool = False
    output: Path | None = None


def get_goal(
    init_file: InitArg,
    map_file: MapFile = None,
    in_class: Annotated[
        str | None,
        typer.Option(
            "--in-class",
            metavar="ENC",
            help="The shortest path homotopic to this encoding (cells joined by commas, as "
            "--encoding prints them).",
        ),
    ] = None,
    alternatives: Annotated[
        int | None,
        typer.Option(
            "--alternatives",
            metavar="K",
            click_type=WHOLE,
            help="Up to K pairwise non-homotopic shortest paths per goal, shortest first.",
        ),
    ] = None,
    goal: Goals = [],  # noqa: B006 (typer's default, never mutated)
    goals_file: GoalsFile = None,
    fmt: FormatOption = None,
    encoding: Encoding = False,
    snap: Snap = False,
    quiet: QuietGoals = False,
    output: AnswersFile = None,
) -> None:
    if in_class is not None and alternatives is not None:
        raise usage_error("--in-class and --alternatives exclude each other")
    fmt = output_format(fmt, output, Format.text)
    goals = GoalQuery(goal, goals_file, fmt, encoding, snap, quiet, output)
    if output is not None:
        output_path(output, inputs=(init_file, map_file, goals_file))
    if in_class is not None or alternatives is not None:
        classes(init_file, map_file, in_class, alternatives, goals)
        return
    answer(init_file, map_file, goals)


get_goal.__doc__ = HELP


def check_goals(goals: GoalQuery) -> None:
    from cdt_cli.cli.options import check_goals_source

    if not goals.goal and goals.goals_file is None:
        raise CdtError("no goals: give --goal X Y or --goals FILE")
    if goals.goals_file is not None:
        check_goals_source(goals.goals_file)


def classes(
    init_file: Path,
    map_file: Path | None,
    in_class: str | None,
    alternatives: int | None,
    goals: GoalQuery,
) -> None:
    """``--in-class`` / ``--alternatives``: rows per homotopy class (cli/homotopy.py)."""
    from cdt_cli.api import load_init
    from cdt_cli.cli.homotopy import write_classes

    if alternatives is not None and alternatives < 1:
        raise CdtError(f"--alternatives must be at least 1, got {alternatives}")
    check_goals(goals)
    lines = GoalLines(goals.goals_file) if goals.goals_file is not None else None
    points = list(_goals(goals.goal, lines))
    init = load_init(init_file, map_path=map_file)
    outcome = Outcome(goals.quiet)
    with atomic_output(goals.output) as out:
        # the class of each row is the point here: CSV always has the encoding column
        lead = ("rank",) if alternatives else ()
        writer = _Writer(Format(goals.fmt), lead=lead, encoding=True, out=out)
        complete = False
        try:
            write_classes(init, points, in_class, alternatives, writer, outcome)
            complete = True
        finally:
            writer.close(complete)
    outcome.exit()


def answer(init_file: Path, map_file: Path | None, goals: GoalQuery) -> None:
    """GetGoal for every goal given, streamed to stdout (or ``goals.output``)."""
    from cdt_cli.api import load_init

    check_goals(goals)
    init = load_init(init_file, map_path=map_file)
    several = len(init.starts) > 1  # answers name their nearest start

    def annotate(r, d: dict) -> None:
        if several:
            d["source"] = init.source_of(r)
        if goals.encoding and r.path is not None:
            d["encoding"] = init.encoding(r)

    write_answers(
        goals,
        lambda chunk: init.get_goals(chunk, snap=goals.snap),
        annotate,
        lead=("source",) if several else (),
    )


def write_answers(
    goals: GoalQuery,
    answer_chunk: Callable[[list], list],
    annotate: Callable[[object, dict], None],
    lead: tuple[str, ...] = (),
) -> None:
    """Stream the goals given in chunks through ``answer_chunk`` (goals -> GoalResults), each
    answer's dict completed by ``annotate``, to stdout (or ``goals.output``, replaced once
    every goal is answered); then exit with the outcome's code. get-goal, path and plan share
    it: same formats, messages, exit codes."""
    goals_file = goals.goals_file
    lines = GoalLines(goals_file) if goals_file is not None else None
    outcome = Outcome(goals.quiet)
    with atomic_output(goals.output) as out:
        writer = _Writer(Format(goals.fmt), lead=lead, encoding=goals.encoding, out=out)
        complete = False
        try:
            chunks = _chunks(_goals(goals.goal, lines), CHUNK, lines and lines.waiting)
            for chunk in chunks:
                for r in answer_chunk(chunk):
                    d = r.to_json()
                    annotate(r, d)
                    outcome.note(r)
                    writer.write(d, r.turns)
                if lines is not None and lines.pipe is not None:
                    out.flush()  # a query pipe: the answers so far, before waiting for more
            complete = True
        finally:
            writer.close(complete)
    outcome.exit()
