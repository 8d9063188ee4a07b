"""cdt plan: map + starts + goals -> paths in one command, reusing cached builds and SetInits.

The map and the SetInit are looked up in the cache (cli.plan_cache) by the input's content, the
build options and the starts; only what is missing or damaged is computed. Several starts give
one SetInit from all of them (as set-init's repeated --start): each answer is the distance to
the nearest start, naming it. One goal from one start with no SetInit cached is answered by
the point-to-point search (cli.path) instead, which needs the map alone. The answer is written
by get-goal itself, so formats, messages and exit codes are exactly get-goal's.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.budget import DEFAULT_MAX_PIECES, DEFAULT_MAX_VERTICES
from cdt_cli.cli import get_goal, path
from cdt_cli.cli.get_goal import GoalQuery
from cdt_cli.cli.options import output_path, progress_printer
from cdt_cli.cli.params import (
    EXIT_CODES,
    AnswersFile,
    Close,
    Crs,
    Encoding,
    Format,
    FormatOption,
    FrameOption,
    FreeThresh,
    Goals,
    GoalsFile,
    Inflate,
    MapInput,
    MaxPieces,
    MaxPixels,
    MaxVertices,
    MethodOption,
    Negate,
    OccupiedThresh,
    QuietGoals,
    Simplify,
    Snap,
    Starts,
    Unknown,
    UnknownOption,
    build_kwargs,
    output_format,
)
from cdt_cli.io.readers import DEFAULT_MAX_PIXELS

HELP = f"""Paths from a map file in one command: build-map, set-init and get-goal, cached.

The built map and the SetInit are cached (in $XDG_CACHE_HOME/cdt, default ~/.cache/cdt), keyed
by the map's content, the options and the starts, so planning again on the same map and start
only answers the goals. Several --start give one SetInit from all of them, as set-init does.
Output as cdt get-goal.

{EXIT_CODES}"""

#: build options added after plan first cached maps, and their defaults: they key the cache
#: only when given another value, so that the maps cached before them still key the same
LATER_OPTIONS = {
    "method": None,
    "crs": None,
    "max_pixels": DEFAULT_MAX_PIXELS,
    "max_vertices": DEFAULT_MAX_VERTICES,
}


def plan(
    source: MapInput,
    start: Starts,
    cache_dir: Annotated[
        Path | None, typer.Option("--cache-dir", metavar="DIR", help="Cache folder to use.")
    ] = None,
    cache_max: Annotated[
        str | None,
        typer.Option(
            "--cache-max",
            metavar="SIZE",
            help="Cache size cap, e.g. 500M or 2G (default $CDT_CACHE_MAX, else 2G); the least "
            "recently used entries are removed past it.",
        ),
    ] = None,
    json_out: Annotated[
        bool,
        typer.Option(
            "--json",
            hidden=True,  # --json prints a summary elsewhere; kept so that old command lines work
            help="Deprecated: --format json.",
        ),
    ] = False,
    goal: Goals = [],  # noqa: B006 (typer's default, never mutated)
    goals_file: GoalsFile = None,
    fmt: FormatOption = None,
    encoding: Encoding = False,
    snap: Snap = False,
    quiet: QuietGoals = False,
    output: AnswersFile = None,
    occupied_thresh: OccupiedThresh = None,
    free_thresh: FreeThresh = None,
    negate: Negate = None,
    unknown: UnknownOption = Unknown.obstacle,
    inflate: Inflate = 0.0,
    simplify: Simplify = None,
    frame: FrameOption = None,
    crs: Crs = None,
    method: MethodOption = None,
    close: Close = 0,
    max_pixels: MaxPixels = DEFAULT_MAX_PIXELS,
    max_vertices: MaxVertices = DEFAULT_MAX_VERTICES,
    max_pieces: MaxPieces = DEFAULT_MAX_PIECES,
) -> None:
    from cdt_cli.cli.plan_cache import entry_for, evict, fill, max_bytes_from, trusted

    options = build_kwargs(locals())
    if json_out:
        fmt = Format.json
        if not quiet:
            print("cdt: note: plan --json is deprecated: use --format json", file=sys.stderr)
    fmt = output_format(fmt, output, Format.text)
    goals = GoalQuery(goal, goals_file, fmt, encoding, snap, quiet, output)
    get_goal.check_goals(goals)  # bad goals are refused before any build
    if output is not None:
        output_path(output, inputs=(source, goals_file))
    max_bytes = max_bytes_from(cache_max)
    for name, unset in LATER_OPTIONS.items():
        if options[name] == unset:
            del options[name]
    entry = entry_for(source, start, options, snap=snap, root=cache_dir)
    # one goal and no SetInit cached for one start: a point-to-point search answers it
    one_goal = len(start) == 1 and len(goal) == 1 and goals_file is None
    with progress_printer(quiet) as stages:
        progress = None if quiet else stages

        def warn(message: str) -> None:  # said even with -q: the cache was not trusted
            stages.note(f"cdt: {message}")

        with trusted(entry, warn) as entry:
            point_to_point = one_goal and not entry.is_filled()
            fill(
                entry,
                source,
                start,
                options,
                snap=snap,
                progress=progress,
                with_init=not point_to_point,
                max_pieces=max_pieces,
            )
            removed = evict(entry.root, max_bytes, keep=entry.map_key)
            if removed and progress is not None:
                stages.note(
                    f"cdt: cache over {max_bytes:,} bytes: removed {len(removed)} least recently"
                    " used"
                )
            if point_to_point:
                path.answer(entry.map_file, start[0], goals)
            else:
                get_goal.answer(entry.init_file, entry.map_file, goals)


plan.__doc__ = HELP
