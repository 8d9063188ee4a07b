"""The command line's parameters, each declared once as an ``Annotated`` type (typer on click).

A subcommand's signature names the parameters it takes by these types, so the same option has
the same name, help and checks in every command that takes it (the goal options of get-goal,
path, plan and pairs; the build options of build-map and plan). Defaults are in the
signatures, as typer's ``Annotated`` form wants.

Where typer has no type for a value, a click type does the work (``click_type=``):

- ``Numbers(n)`` reads n numbers each time its option is given: ``--start X Y`` is one point;
  declared on a list, the option repeats (``--goal X Y --goal X Y``, a list of points). click
  takes the n words after the option whatever they look like, so ``--goal 5 -5e6`` works; a
  word that is an option (``--start 1 -o x``) or not a finite plain decimal is a usage error
  naming the option.
- ``NUMBER`` and ``WHOLE`` read every float and int option by the one strict parser
  (``cdt_cli.numbers``: plain ASCII decimal, finite, bounded), where click's own types would
  take ``inf``, ``nan`` or ``1_000``.

typer >= 0.26 carries its own copy of click and takes no click types, so it could declare
neither without reaching into its private modules: cdt asks for typer < 0.26 and the click
package (pyproject.toml).
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import click
import typer

from cdt_cli.budget import BYTES_PER_PIECE
from cdt_cli.errors import CdtError, shown
from cdt_cli.numbers import is_number, problem


def usage_error(message: str) -> click.UsageError:
    """A usage error of the command being run (shown after its usage line, exit 2)."""
    return click.UsageError(message, ctx=click.get_current_context(silent=True))


class Numbers(click.ParamType):
    """``arity`` numbers (pairs of coordinates) each time the option is given, as a tuple of
    floats; a word that is an option or not a finite plain decimal is a usage error naming
    the option."""

    is_composite = True
    name = "numbers"

    def __init__(self, arity: int) -> None:
        self.arity = arity

    def convert(self, value, param, ctx):
        from cdt_cli.cli.options import parse_point

        words = tuple(value)
        if all(isinstance(v, float) for v in words):  # a default, already numbers
            return words
        name = param.opts[0] if param is not None else "point"
        flags = [t for t in words if t.startswith("-") and not is_number(t)]
        if flags:
            metavar = param.metavar if param is not None else ""
            raise click.UsageError(
                f"{name} takes {self.arity} numbers {metavar}, got '{' '.join(words)}' "
                f"({flags[0]} is an option, not a number)",
                ctx=ctx,
            )
        try:
            return sum((parse_point(words[i : i + 2], name) for i in range(0, self.arity, 2)), ())
        except CdtError as e:
            raise click.UsageError(str(e), ctx=ctx) from None


class Number(click.ParamType):
    """A float (``NUMBER``) or an int (``WHOLE``) read by the strict parser."""

    def __init__(self, kind: type) -> None:
        self.kind = kind
        self.name = kind.__name__

    def convert(self, value, param, ctx):
        if isinstance(value, int | float) and not isinstance(value, bool):  # a default
            return self.kind(value)
        why = problem(value, integer=self.kind is int)
        if why:
            self.fail(f"{shown(value, 40)!r} {why}.", param, ctx)
        return self.kind(value)


POINT, WINDOW = Numbers(2), Numbers(4)
NUMBER, WHOLE = Number(float), Number(int)

#: a point as the commands get it: (x, y), finite floats. Declared as a bare ``tuple``: typer
#: would read ``tuple[float, float]`` itself, with click's lenient float.
Point = tuple


def _flag(*names: str, help: str):
    """An on/off option given by its name alone (help shows no value and no default)."""
    return typer.Option(*names, help=help, show_default=False)


def _file_argument(metavar: str, help: str):
    return typer.Argument(metavar=metavar, help=help, show_default=False)


# -- arguments ---------------------------------------------------------------------------------

MapArg = Annotated[Path, _file_argument("MAP", "A .cdtmap file from build-map.")]
InitArg = Annotated[Path, _file_argument("INIT", "A .cdtinit file from set-init.")]
MapInput = Annotated[
    Path,
    _file_argument(
        "INPUT", "Map: PNG/PGM/BMP/TIFF/JPEG image, ROS map YAML, MovingAI .map, or GeoJSON."
    ),
]

# -- output and messages -----------------------------------------------------------------------


def output_option(help: str):
    """``-o/--output FILE``."""
    return typer.Option("--output", "-o", metavar="FILE", help=help, show_default=False)


Quiet = Annotated[
    bool,
    _flag(
        "--quiet",
        "-q",
        help="No progress on stderr and no summary on stdout (--json still prints it).",
    ),
]
Json = Annotated[bool, _flag("--json", help="Print the summary as one JSON object.")]
MapFile = Annotated[
    Path | None,
    typer.Option("--map", metavar="MAP", help="The .cdtmap, if it has moved since set-init."),
]

# -- the goal options: get-goal, path, plan, pairs -----------------------------------------------


class Format(str, Enum):
    text = "text"
    json = "json"
    jsonl = "jsonl"
    csv = "csv"
    geojson = "geojson"


Start = Annotated[
    Point,
    typer.Option(
        "--start",
        click_type=POINT,
        metavar="X Y",
        help="Start, in the map's frame.",
        show_default=False,
    ),
]
Starts = Annotated[
    list[Point],
    typer.Option(
        "--start",
        click_type=POINT,
        metavar="X Y",
        help="Start point, in the map's frame (repeat for several sources: each answer is the "
        "distance to the nearest start).",
        show_default=False,
    ),
]
Goals = Annotated[
    list[Point],
    typer.Option(
        "--goal",
        click_type=POINT,
        metavar="X Y",
        help="A goal point, in the map's frame (repeatable).",
        show_default=False,
    ),
]
GoalsFile = Annotated[
    str | None,
    typer.Option(
        "--goals",
        metavar="FILE|-",
        help="Goals, one 'x,y' or 'x y' per line ('#' comments), or - for stdin "
        "(from a pipe, each line is answered as soon as it is read).",
    ),
]
# the format an answers file's extension names, when --format is not given
FORMAT_OF_SUFFIX = {
    ".txt": Format.text,
    ".json": Format.json,
    ".jsonl": Format.jsonl,
    ".ndjson": Format.jsonl,
    ".csv": Format.csv,
    ".geojson": Format.geojson,
}


def _format_option(default: Format):
    """--format, unset unless given: ``output_format`` then reads it from -o FILE."""
    return Annotated[
        Format | None,
        typer.Option(
            "--format",
            help="Output format [default: the one -o FILE's extension names "
            f"({', '.join(FORMAT_OF_SUFFIX)}), else {default.value}].",
            show_default=False,
        ),
    ]


FormatOption = _format_option(Format.text)
PairsFormat = _format_option(Format.jsonl)


def output_format(fmt: Format | None, output: Path | None, default: Format) -> Format:
    """--format as given, else the format -o FILE's extension names, else ``default``: a
    file named answers.csv gets CSV."""
    if fmt is not None:
        return fmt
    if output is not None:
        return FORMAT_OF_SUFFIX.get(output.suffix.lower(), default)
    return default


Encoding = Annotated[
    bool, _flag("--encoding", help="Add each path's CDT encoding (its sequence of cells).")
]
Snap = Annotated[
    bool,
    _flag(
        "--snap",
        help="Move a start or goal outside free space to the nearest free point (and say so).",
    ),
]
QuietGoals = Annotated[
    bool,
    _flag(
        "--quiet",
        "-q",
        help="No progress or per-goal messages on stderr (each answer still says why a goal "
        "has no path).",
    ),
]
AnswersFile = Annotated[
    Path | None,
    output_option("Write the answers to FILE (atomically, once all are answered)."),
]

EXIT_CODES = """Exit code: 0 every goal answered and reachable; 3 some goal unreachable; 4 some goal
not in free space (outside the map, in an obstacle or unknown), also when some are unreachable;
2 bad input or usage. The other goals are still answered."""

# -- set-init ----------------------------------------------------------------------------------

MaxPieces = Annotated[
    int,
    typer.Option(
        metavar="N",
        click_type=WHOLE,
        help=f"Stop with an error once the encoding sets pass N envelope pieces (about "
        f"{BYTES_PER_PIECE} bytes of memory a piece; see docs/profile.md).",
    ),
]
PairsMaxPieces = Annotated[
    int,
    typer.Option(
        "--max-pieces",
        metavar="N",
        click_type=WHOLE,
        help=f"A start whose SetInit would pass N envelope pieces (about {BYTES_PER_PIECE} "
        "bytes of memory a piece; see docs/profile.md) fails its rows, each saying so; the other "
        "starts are answered, and the exit code is 2.",
    ),
]

# -- the build options: build-map, plan ----------------------------------------------------------


class Unknown(str, Enum):
    obstacle = "obstacle"
    free = "free"


class FrameName(str, Enum):
    pixel = "pixel"
    world = "world"


class Method(str, Enum):
    hm = "hm"
    authors = "authors"


#: the build options' parameter names, as build_map's keyword arguments
BUILD = (
    "occupied_thresh",
    "free_thresh",
    "negate",
    "unknown",
    "inflate",
    "simplify",
    "frame",
    "crs",
    "method",
    "close",
    "max_pixels",
    "max_vertices",
)

OccupiedThresh = Annotated[
    float | None,
    typer.Option(
        metavar="T",
        click_type=NUMBER,
        help="Occupied if occupancy > T (default 0.65, or the YAML's).",
    ),
]
FreeThresh = Annotated[
    float | None,
    typer.Option(
        metavar="T", click_type=NUMBER, help="Free if occupancy < T (default 0.25, or the YAML's)."
    ),
]
Negate = Annotated[
    bool | None,
    typer.Option(
        "--negate/--no-negate",
        help="White is occupied (default: the YAML's, else no).",
        show_default=False,
    ),
]
UnknownOption = Annotated[
    Unknown,
    typer.Option(help="How unknown cells count (default obstacle).", show_default=False),
]
Inflate = Annotated[
    float,
    typer.Option(
        metavar="R",
        click_type=NUMBER,
        help="Robot radius R: grow obstacles by a disc of radius R, in the map's units: "
        "metres for a ROS map (pixels with --frame pixel), pixels for an image, the "
        "CRS's unit for GeoJSON (metres for lon/lat).",
    ),
]
Simplify = Annotated[
    float | None,
    typer.Option(
        metavar="EPS",
        click_type=NUMBER,
        help="Simplification tolerance EPS: pixels for rasters (default 1; 0 = "
        "pixel-exact), the map's units for GeoJSON (default 0; metres for lon/lat).",
    ),
]
FrameOption = Annotated[
    FrameName | None,
    typer.Option("--frame", help="Coordinates of a ROS map: world (default) or pixel."),
]
Crs = Annotated[
    str | None,
    typer.Option(
        metavar="CRS",
        help="CRS of a GeoJSON map's coordinates: EPSG:32629, lonlat (RFC 7946 WGS84), "
        "any CRS PROJ knows, or planar (default: the file's crs member, else planar). "
        "Lon/lat is planned in metres.",
    ),
]
MethodOption = Annotated[
    Method | None,
    typer.Option(
        "--method", help="Convex dissection method (default: the faster, see docs/dissection.md)."
    ),
]
Close = Annotated[
    int,
    typer.Option(
        metavar="PX",
        click_type=WHOLE,
        help="Merge SLAM speckle: close the obstacles with a disc of PX pixels (only adds "
        "obstacle; also fills gaps narrower than about 2*PX). See docs/robustness.md.",
    ),
]
MaxPixels = Annotated[
    int,
    typer.Option(
        metavar="N",
        click_type=WHOLE,
        help="Refuse images with more pixels than N, before decoding them (about 3.5 "
        "bytes of memory a pixel).",
    ),
]
MaxVertices = Annotated[
    int,
    typer.Option(
        metavar="N",
        click_type=WHOLE,
        help="Refuse maps whose free space has more vertices than N, once traced or read "
        "(about 2.5 kB of memory a vertex; see docs/robustness.md).",
    ),
]


def build_kwargs(values: dict) -> dict:
    """The build options among a command's parameter values (``locals()`` at its start), as
    ``build_map``'s keyword arguments (enums as their names)."""
    return {k: (v.value if isinstance(v, Enum) else v) for k, v in values.items() if k in BUILD}
