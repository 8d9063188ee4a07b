"""cdt plan: map + start + goals -> paths in one command, reusing cached builds and SetInits.

The map and the SetInit are looked up in the cache (cdt_cli.cache) by the input's content, the
build options and the start; only what is missing or damaged is computed. The answer is written
by get-goal itself, so formats, messages and exit codes are exactly get-goal's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cdt_cli.cli import get_goal
from cdt_cli.cli.options import ArgParser, check_goals_source, parse_point
from cdt_cli.errors import CdtError

HELP = """Paths from a map file in one command: build-map, set-init and get-goal, cached.

The built map and the SetInit are cached (in $XDG_CACHE_HOME/cdt, default ~/.cache/cdt), keyed
by the map's content, the options and the start, so planning again on the same map and start
only answers the goals.

Output and exit codes as cdt get-goal: 0 every goal reachable; 3 some goal unreachable;
2 bad input."""


def parser() -> argparse.ArgumentParser:
    p = ArgParser("cdt plan", HELP)
    p.add_argument(
        "source",
        metavar="INPUT",
        type=Path,
        help="Map: image, ROS map YAML, MovingAI .map or GeoJSON (as build-map).",
    )
    p.add_argument(
        "--start", nargs=2, required=True, metavar=("X", "Y"), help="Start, in the map's frame."
    )
    get_goal.add_goal_arguments(p.add_argument_group("goals and output (as get-goal)"))
    build = p.add_argument_group("map options (as build-map)")
    build.add_argument("--simplify", type=float, metavar="EPS", help="Tolerance in pixels.")
    build.add_argument("--inflate", type=float, default=0.0, metavar="R", help="Robot radius.")
    build.add_argument(
        "--close",
        type=int,
        default=0,
        metavar="PX",
        help="Merge speckle: close obstacles by a disc of PX pixels.",
    )
    build.add_argument("--occupied-thresh", type=float, metavar="T")
    build.add_argument("--free-thresh", type=float, metavar="T")
    build.add_argument("--negate", action=argparse.BooleanOptionalAction, default=None)
    build.add_argument("--unknown", choices=["obstacle", "free"], default="obstacle")
    build.add_argument("--frame", choices=["pixel", "world"], help="For ROS maps (default world).")
    p.add_argument("--cache-dir", type=Path, metavar="DIR", help="Cache folder to use.")
    p.add_argument(
        "--cache-max",
        metavar="SIZE",
        help="Cache size cap, e.g. 500M or 2G (default $CDT_CACHE_MAX, else 2G); the least "
        "recently used entries are removed past it.",
    )
    p.add_argument("--quiet", "-q", action="store_true", help="No progress messages on stderr.")
    return p


def main(argv: list[str]) -> None:
    """Run ``cdt plan`` with its arguments (parsed here: --goal X Y repeats)."""
    from cdt_cli.cache import entry_for, evict, fill, max_bytes_from

    a = parser().parse_args(argv)
    start = parse_point(a.start, "--start")
    for g in a.goal:
        parse_point(g, "--goal")  # bad goals are refused before any build
    if not a.goal and a.goals_file is None:
        raise CdtError("no goals: give --goal X Y or --goals FILE")
    if a.goals_file is not None:
        check_goals_source(a.goals_file)
    max_bytes = max_bytes_from(a.cache_max)
    options = {
        "occupied_thresh": a.occupied_thresh,
        "free_thresh": a.free_thresh,
        "negate": a.negate,
        "unknown": a.unknown,
        "frame": a.frame,
        "simplify": a.simplify,
        "inflate": a.inflate,
        "close": a.close,
    }
    entry = entry_for(a.source, start, options, snap=a.snap, root=a.cache_dir)
    progress = None if a.quiet else _report
    fill(entry, a.source, start, options, snap=a.snap, progress=progress)
    removed = evict(entry.root, max_bytes, keep=entry.map_key)
    if removed and progress is not None:
        progress(f"cache over {max_bytes:,} bytes: removed {len(removed)} least recently used")
    get_goal.get_goal(
        entry.init_file, a.goal, a.goals_file, a.fmt, a.encoding, entry.map_file, a.snap
    )


def _report(message: str) -> None:
    print(f"cdt: {message}", file=sys.stderr, flush=True)
