"""cdt pairs: optimal paths for many (start, goal) pairs, one SetInit per distinct start.

Pairs come from a file of ``sx,sy,gx,gy`` lines (or stdin) or from a MovingAI scenario
(``.scen``, whose coordinates are cell corners of the pixel frame). Rows come out in input
order, each with its start; exit codes as get-goal (3: some unreachable, 4: some not free).
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path

import numpy as np
import typer

from cdt_cli.cli.get_goal import Format, Outcome, _Writer
from cdt_cli.cli.options import goal_lines, parse_point
from cdt_cli.cli.params import EXIT_CODES, QUIET_GOALS, usage_error
from cdt_cli.errors import CdtError

HELP = f"""Answer many (start, goal) pairs: one SetInit per distinct start, in parallel.

{EXIT_CODES.replace("goal", "pair")}"""


def read_pairs(source: str) -> tuple[np.ndarray, np.ndarray]:
    """(starts, goals) from ``sx,sy,gx,gy`` lines (commas or spaces; '#' comments)."""
    starts, goals = [], []
    for where, n, text in goal_lines(source):
        parts = text.replace(",", " ").split()
        if len(parts) != 4:
            raise CdtError(f"{where}:{n}: expected 'sx,sy,gx,gy', got {text!r}")
        starts.append(parse_point(parts[:2], f"{where}:{n}: start"))
        goals.append(parse_point(parts[2:], f"{where}:{n}: goal"))
    return _arrays(starts, goals)


def read_scen(path: str) -> tuple[np.ndarray, np.ndarray]:
    """(starts, goals) of a MovingAI scenario, in the pixel frame (x y taken as a corner).

    A line is ``bucket map width height sx sy gx gy optimal`` (tab-separated); an optional
    ``version`` line heads the file.
    """
    starts, goals = [], []
    for where, n, text in goal_lines(path, comments=False):  # a map name may hold '#'
        if n == 1 and text.split()[0].lower() == "version":
            continue
        fields = text.split("\t") if "\t" in text else text.split()
        if len(fields) != 9:
            raise CdtError(
                f"{where}:{n}: a scenario line has 9 fields "
                f"(bucket map width height sx sy gx gy optimal), got {len(fields)}"
            )
        starts.append(parse_point(fields[4:6], f"{where}:{n}: start"))
        goals.append(parse_point(fields[6:8], f"{where}:{n}: goal"))
    return _arrays(starts, goals)


def _arrays(starts: list, goals: list) -> tuple[np.ndarray, np.ndarray]:
    if not starts:
        raise CdtError("no pairs given")
    return np.array(starts, dtype=np.float64), np.array(goals, dtype=np.float64)


class PairsFormat(str, Enum):
    jsonl = "jsonl"
    csv = "csv"
    json = "json"
    geojson = "geojson"
    text = "text"


def pairs(
    map_file: Path = typer.Argument(
        ..., metavar="MAP", help="A .cdtmap file from build-map.", show_default=False
    ),
    pairs_file: str | None = typer.Option(
        None,
        "--pairs",
        metavar="FILE|-",
        help="Pairs, one 'sx,sy,gx,gy' per line in the map's frame ('#' comments), - for stdin.",
    ),
    scen_file: str | None = typer.Option(
        None,
        "--scen",
        metavar="FILE.scen",
        help="A MovingAI scenario; its x y are corners of the map's pixel frame.",
    ),
    fmt: PairsFormat = typer.Option(
        PairsFormat.jsonl, "--format", help="Output format (default jsonl).", show_default=False
    ),
    jobs: int | None = typer.Option(
        None,
        "--jobs",
        metavar="N",
        help="Worker processes (default and at most: every core; 1: this process only).",
    ),
    scheduler: str | None = typer.Option(
        None,
        "--scheduler",
        metavar="ADDRESS",
        help="Run the SetInits on a Dask cluster (tcp://HOST:PORT; waits CDT_SCHEDULER_TIMEOUT "
        "seconds, default 30, for a worker); needs cdt-cli[dask].",
    ),
    quiet: bool = QUIET_GOALS,
) -> None:
    if (pairs_file is None) == (scen_file is None):
        raise usage_error("give one of --pairs FILE or --scen FILE.scen")
    if jobs is not None and jobs < 1:
        raise CdtError(f"--jobs must be at least 1, got {jobs}")
    run_pairs(map_file, pairs_file, scen_file, fmt.value, jobs, scheduler, quiet)


pairs.__doc__ = HELP


def run_pairs(
    map_file: Path,
    pairs_file: str | None,
    scen_file: str | None,
    fmt: str,
    jobs: int | None,
    scheduler: str | None,
    quiet: bool = False,
) -> None:
    """Read the pairs, answer them all, write the rows in input order."""
    from cdt_cli.api import load_map

    m = load_map(map_file)
    if scen_file is not None:
        starts, goals = read_scen(scen_file)
        starts, goals = m.frame.to_frame(starts), m.frame.to_frame(goals)
    else:
        starts, goals = read_pairs(pairs_file)
    results = m.pairs(starts, goals, jobs=jobs, scheduler=scheduler)
    writer = _Writer(Format(fmt), lead=("start",))
    outcome = Outcome(quiet)
    try:
        for r in results:
            outcome.note(r)
            writer.write(r.to_json(), r.turns)
    finally:
        writer.close()
    outcome.exit()
