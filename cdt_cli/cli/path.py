"""cdt path: optimal paths from one start to goals by the point-to-point search, no SetInit.

For a few goals from a start this is faster than set-init + get-goal (each goal is one search
toward it; docs/point_to_point.md); the answers, formats, messages and exit codes are
get-goal's (the writer is get-goal's own).
"""

from __future__ import annotations

from pathlib import Path

from cdt_cli.cli import get_goal
from cdt_cli.cli.get_goal import GoalQuery
from cdt_cli.cli.options import output_path
from cdt_cli.cli.params import (
    EXIT_CODES,
    AnswersFile,
    Encoding,
    Format,
    FormatOption,
    Goals,
    GoalsFile,
    MapArg,
    QuietGoals,
    Snap,
    Start,
    output_format,
)

HELP = f"""Optimal paths from a start to goals on a built map, searched goal by goal (no SetInit).

The same answers as set-init then get-goal; faster when there are few goals per start.

{EXIT_CODES}"""


def path(
    map_file: MapArg,
    start: Start,
    goal: Goals = [],  # noqa: B006 (typer's default, never mutated)
    goals_file: GoalsFile = None,
    fmt: FormatOption = None,
    encoding: Encoding = False,
    snap: Snap = False,
    quiet: QuietGoals = False,
    output: AnswersFile = None,
) -> None:
    if output is not None:
        output_path(output, inputs=(map_file, goals_file))
    fmt = output_format(fmt, output, Format.text)
    answer(map_file, start, GoalQuery(goal, goals_file, fmt, encoding, snap, quiet, output))


path.__doc__ = HELP


def answer(map_file: Path, start: tuple[float, float], goals: GoalQuery) -> None:
    """The search from ``start`` to every goal given, written as get-goal writes (``cdt plan``
    calls it too)."""
    from cdt_cli.api import load_map

    get_goal.check_goals(goals)
    m = load_map(map_file)
    origin, _ = m._free_start(start, goals.snap)

    def annotate(r, d: dict) -> None:
        if goals.encoding and r.local_path is not None:
            from cdt_cli.planning.homotopy import cell_sequence

            d["encoding"] = cell_sequence(m.topology, m.locator, r.local_path)

    get_goal.write_answers(
        goals, lambda chunk: m.path_results(origin, chunk, snap=goals.snap), annotate
    )
