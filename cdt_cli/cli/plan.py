"""cdt plan: map + start + goals -> paths in one command, reusing cached builds and SetInits.

The map and the SetInit are looked up in the cache (cli.plan_cache) by the input's content, the
build options and the start; only what is missing or damaged is computed. One goal from a start
with no SetInit cached is answered by the point-to-point search (cli.path) instead, which
needs the map alone. The answer is written
by get-goal itself, so formats, messages and exit codes are exactly get-goal's.
"""

from __future__ import annotations

from pathlib import Path

import typer

from cdt_cli.cli import get_goal, path
from cdt_cli.cli.options import progress_printer
from cdt_cli.cli.params import (
    BUILD_OPTIONS,
    EXIT_CODES,
    GOAL_OPTIONS,
    build_kwargs,
    point_option,
    with_options,
)

HELP = f"""Paths from a map file in one command: build-map, set-init and get-goal, cached.

The built map and the SetInit are cached (in $XDG_CACHE_HOME/cdt, default ~/.cache/cdt), keyed
by the map's content, the options and the start, so planning again on the same map and start
only answers the goals. Output as cdt get-goal.

{EXIT_CODES}"""


def plan(
    source: Path = typer.Argument(
        ...,
        metavar="INPUT",
        help="Map: image, ROS map YAML, MovingAI .map or GeoJSON (as build-map).",
        show_default=False,
    ),
    start: str = point_option(..., "--start", help="Start, in the map's frame."),
    cache_dir: Path | None = typer.Option(
        None, "--cache-dir", metavar="DIR", help="Cache folder to use."
    ),
    cache_max: str | None = typer.Option(
        None,
        "--cache-max",
        metavar="SIZE",
        help="Cache size cap, e.g. 500M or 2G (default $CDT_CACHE_MAX, else 2G); the least "
        "recently used entries are removed past it.",
    ),
    json_out: bool = typer.Option(
        False,
        "--json",
        show_default=False,
        hidden=True,  # --json prints a summary elsewhere; kept so that old command lines work
        help="The answers as JSON: --format json.",
    ),
    *,
    goals: dict,
    build: dict,
) -> None:
    from cdt_cli.cli.plan_cache import entry_for, evict, fill, max_bytes_from, trusted

    if json_out:
        goals = {**goals, "fmt": "json"}
    get_goal.check_goals(goals)  # bad goals are refused before any build
    max_bytes = max_bytes_from(cache_max)
    options = build_kwargs(build)
    unset_values = {"method": None, "crs": None}
    unset_values.update({k: BUILD_OPTIONS[k][1].default for k in ("max_pixels", "max_vertices")})
    for name, unset in unset_values.items():
        if options[name] == unset:  # options plan gained later key the cache only when given
            del options[name]
    entry = entry_for(source, start, options, snap=goals["snap"], root=cache_dir)
    # one goal and no SetInit cached for this start: a point-to-point search answers it
    one_goal = len(goals["goal"]) == 1 and goals["goals_file"] is None
    with progress_printer(goals["quiet"]) as stages:
        progress = None if goals["quiet"] else stages

        def warn(message: str) -> None:  # said even with -q: the cache was not trusted
            stages.note(f"cdt: {message}")

        with trusted(entry, warn) as entry:
            point_to_point = one_goal and not entry.is_filled()
            fill(
                entry,
                source,
                start,
                options,
                snap=goals["snap"],
                progress=progress,
                with_init=not point_to_point,
            )
            removed = evict(entry.root, max_bytes, keep=entry.map_key)
            if removed and progress is not None:
                stages.note(
                    f"cdt: cache over {max_bytes:,} bytes: removed {len(removed)} least recently"
                    " used"
                )
            if point_to_point:
                path.answer(entry.map_file, start, goals)
            else:
                get_goal.answer(entry.init_file, entry.map_file, goals)


plan.__doc__ = HELP
plan = with_options(BUILD_OPTIONS, "build")(with_options(GOAL_OPTIONS, "goals")(plan))
