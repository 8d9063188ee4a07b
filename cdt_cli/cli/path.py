"""cdt path: optimal paths from one start to goals by the point-to-point search, no SetInit.

For a few goals from a start this is faster than set-init + get-goal (each goal is one search
toward it; docs/point_to_point.md); the answers, formats, messages and exit codes are
get-goal's (the writer is get-goal's own).
"""

from __future__ import annotations

from pathlib import Path

import typer

from cdt_cli.cli import get_goal
from cdt_cli.cli.params import EXIT_CODES, GOAL_OPTIONS, point_option, with_options

HELP = f"""Optimal paths from a start to goals on a built map, searched goal by goal (no SetInit).

The same answers as set-init then get-goal; faster when there are few goals per start.

{EXIT_CODES}"""


def path(
    map_file: Path = typer.Argument(
        ..., metavar="MAP", help="A .cdtmap file from build-map.", show_default=False
    ),
    start: str = point_option(..., "--start", help="Start, in the map's frame."),
    *,
    goals: dict,
) -> None:
    answer(map_file, start, goals)  # the point option parsed it (cli.params.PointOption)


def answer(map_file: Path, start: tuple[float, float], goals: dict) -> None:
    """The search from ``start`` to every goal given (GOAL_OPTIONS' values), written as
    get-goal writes (``cdt plan`` calls it with its own parsed start)."""
    from cdt_cli.api import load_map

    get_goal.check_goals(goals)
    m = load_map(map_file)
    origin, _ = m._free_start(start, goals["snap"])

    def annotate(r, d: dict) -> None:
        if goals["encoding"] and r.local_path is not None:
            from cdt_cli.planning.homotopy import cell_sequence

            d["encoding"] = cell_sequence(m.topology, m.locator, r.local_path)

    get_goal.write_answers(
        goals, lambda chunk: m.path_results(origin, chunk, snap=goals["snap"]), annotate
    )


path.__doc__ = HELP
path = with_options(GOAL_OPTIONS, "goals")(path)
