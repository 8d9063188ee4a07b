"""Command-line parameters declared once and shared by the subcommands (typer on click).

typer cannot declare a repeated option of several values (``--goal X Y`` again and again). Such
an option is declared here with ``point_option``: a ``list[str]`` typer option whose metavar
names its values ("X Y", "X0 Y0 X1 Y1"); ``CdtCommand`` turns it into a click option taking that
many values each time (click reads them whatever they look like, so ``--goal 5 -5e6`` works),
checked as finite numbers. Every subcommand uses ``CdtCommand``, so help and usage errors look
the same everywhere.

Option groups used by several commands (the build options of build-map and plan; the goal and
output options of get-goal and plan) are declared once and added to a command's signature by a
decorator, as rasterio's ``rio/options.py`` does for click.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from enum import Enum
from pathlib import Path

import typer
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

from cdt_cli.errors import CdtError, shown
from cdt_cli.numbers import is_number

try:  # typer >= 0.17 carries its own copy of click
    from typer._click.exceptions import (
        ClickException,
        MissingParameter,
        NoArgsIsHelpError,
        UsageError,
    )
    from typer._click.globals import get_current_context
except ImportError:  # pragma: no cover - older typer on click
    from click import get_current_context
    from click.exceptions import ClickException, MissingParameter, NoArgsIsHelpError, UsageError

__all__ = ["ClickException", "NoArgsIsHelpError", "UsageError"]


def usage_error(message: str) -> UsageError:
    """A usage error of the command being run (shown after its usage line, exit 2)."""
    return UsageError(message, ctx=get_current_context(silent=True))


#: metavar of a point option -> how many numbers it takes each time
POINT_METAVARS = {"X Y": 2, "X0 Y0 X1 Y1": 4}


class PointOption(TyperOption):
    """An option taking several numbers each time it is given: a tuple of floats, or with
    ``multiple`` a list of them. A value that is not a finite number is a usage error naming
    the option (so ``--start 1 -o x`` says what is wrong with ``--start``)."""

    def process_value(self, ctx, value):
        from cdt_cli.cli.options import parse_point

        given = list(value or ()) if self.multiple else ([] if value is None else [value])
        if self.required and not given:
            raise MissingParameter(ctx=ctx, param=self)
        name = self.opts[0]
        points = []
        for v in given:
            flags = [t for t in v if t.startswith("-") and not is_number(t)]
            if flags:
                raise UsageError(
                    f"{name} takes {self.nargs} numbers {self.metavar}, got "
                    f"'{' '.join(v)}' ({flags[0]} is an option, not a number)",
                    ctx=ctx,
                )
            try:
                points.append(
                    sum((parse_point(v[i : i + 2], name) for i in range(0, len(v), 2)), ())
                )
            except CdtError as e:
                raise UsageError(str(e), ctx=ctx) from None
        if self.multiple:
            return points
        return points[0] if points else None


def _plain_value(param, ctx, value):
    """A plain value (``_is_plain``) converted without typer's run-time coercion, which
    imports pydantic: about 50 ms on every query, more than half of numpy's import."""
    kind = param.type_descriptor.annotation
    if value is not None and not isinstance(value, kind):
        try:
            value = _number(kind, value, param, ctx) if kind in (int, float) else kind(value)
        except ValueError:
            if issubclass(kind, Enum):
                choices = ", ".join(repr(m.value) for m in kind)
                message = f"{value!r} is not one of {choices}."
            else:
                message = f"{value!r} is not a valid {kind.__name__}."
            raise typer.BadParameter(message, ctx=ctx, param=param) from None
    if param.required and value is None:
        raise MissingParameter(ctx=ctx, param=param)
    if param.callback is not None:
        value = param.callback(ctx, param, value)
    return value


def _number(kind: type, text: str, param, ctx) -> int | float:
    """An int or float option read by the one strict parser (plain ASCII decimal, bounded)."""
    from cdt_cli.numbers import problem

    why = problem(text, integer=kind is int)
    if why:
        raise typer.BadParameter(f"{shown(text, 40)!r} {why}.", ctx=ctx, param=param)
    return kind(text)


class PlainOption(TyperOption):
    process_value = _plain_value


class PlainArgument(TyperArgument):
    process_value = _plain_value


def _is_plain(param) -> bool:
    """A bool, number, text, path or choice given once (typer without run-time coercion, on
    click's types, has no type_descriptor and needs nothing here)."""
    descriptor = getattr(param, "type_descriptor", None)
    kind = descriptor.annotation if descriptor is not None else None
    return (
        not param.multiple
        and param.nargs == 1
        and (
            kind in (bool, int, float, str, Path)
            or (isinstance(kind, type) and issubclass(kind, Enum))
        )
    )


class CdtCommand(TyperCommand):
    """typer's command with the point options (``POINT_METAVARS``) taking several values, and
    plain values (numbers, text, paths, choices, flags) converted without pydantic."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        _convert(self.params)

    def get_help_option(self, ctx):
        return _convert_one(super().get_help_option(ctx))


class CdtGroup(TyperGroup):
    """typer's group, its own options (--version, --help) converted as CdtCommand's."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        _convert(self.params)

    def get_help_option(self, ctx):
        return _convert_one(super().get_help_option(ctx))


def _convert(params: list) -> None:
    for p in params:
        _convert_one(p)


def _convert_one(p):
    if isinstance(p, TyperOption) and p.metavar in POINT_METAVARS:
        p.nargs = POINT_METAVARS[p.metavar]
        p.__class__ = PointOption
    elif isinstance(p, TyperOption | TyperArgument) and _is_plain(p):
        p.__class__ = PlainOption if isinstance(p, TyperOption) else PlainArgument
    return p


def point_option(default, *names: str, metavar: str = "X Y", help: str) -> typer.Option:
    """A point option: ``list[str]`` in the signature (a list of tuples at run time, or one
    tuple when the signature says ``str``)."""
    return typer.Option(default, *names, metavar=metavar, help=help, show_default=False)


def flag(*names: str, help: str) -> typer.Option:
    """An on/off option given by its name alone (help shows no value and no default)."""
    return typer.Option(False, *names, help=help, show_default=False)


QUIET = flag("--quiet", "-q", help="No progress messages on stderr.")
QUIET_GOALS = flag(
    "--quiet",
    "-q",
    help="No progress or per-goal messages on stderr (each answer still says why a goal has "
    "no path).",
)
JSON = flag("--json", help="Print the summary as one JSON object.")
MAP_FILE = typer.Option(
    None, "--map", metavar="MAP", help="The .cdtmap, if it has moved since set-init."
)


def output_option(help: str) -> typer.Option:
    """``-o/--output FILE``, required."""
    return typer.Option(..., "--output", "-o", metavar="FILE", help=help, show_default=False)


def with_options(group: dict[str, tuple[type, object]], into: str):
    """Add a group of options (name -> (type, typer.Option)) to a command's signature and pass
    their values to it as one dict argument ``into``: the group is declared once, and every
    command using it shows the same help."""

    def decorate(func: Callable) -> Callable:
        sig = inspect.signature(func, eval_str=True)
        own = [p for p in sig.parameters.values() if p.name != into]
        added = [
            inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, default=opt, annotation=t)
            for n, (t, opt) in group.items()
        ]

        @functools.wraps(func)
        def command(**kwargs):
            values = {n: kwargs.pop(n) for n in group}
            return func(**kwargs, **{into: values})

        command.__signature__ = sig.replace(parameters=[*own, *added])
        command.__annotations__ = {p.name: p.annotation for p in [*own, *added]}
        del command.__wrapped__  # typer reads the signature above, not func's
        return command

    return decorate


class Unknown(str, Enum):
    obstacle = "obstacle"
    free = "free"


class FrameName(str, Enum):
    pixel = "pixel"
    world = "world"


class Method(str, Enum):
    hm = "hm"
    authors = "authors"


def _default_max_pixels() -> int:
    from cdt_cli.io.readers import DEFAULT_MAX_PIXELS

    return DEFAULT_MAX_PIXELS


def _default_max_vertices() -> int:
    from cdt_cli.budget import DEFAULT_MAX_VERTICES

    return DEFAULT_MAX_VERTICES


#: build-map's options, shared with plan (values as build_map's keyword arguments)
BUILD_OPTIONS: dict[str, tuple[type, object]] = {
    "occupied_thresh": (
        float | None,
        typer.Option(
            None, metavar="T", help="Occupied if occupancy > T (default 0.65, or the YAML's)."
        ),
    ),
    "free_thresh": (
        float | None,
        typer.Option(
            None, metavar="T", help="Free if occupancy < T (default 0.25, or the YAML's)."
        ),
    ),
    "negate": (
        bool | None,
        typer.Option(
            None,
            "--negate/--no-negate",
            help="White is occupied (default: the YAML's, else no).",
            show_default=False,
        ),
    ),
    "unknown": (
        Unknown,
        typer.Option(
            Unknown.obstacle, help="How unknown cells count (default obstacle).", show_default=False
        ),
    ),
    "inflate": (
        float,
        typer.Option(
            0.0,
            metavar="R",
            help="Robot radius R: grow obstacles by a disc of radius R, in the map's units.",
        ),
    ),
    "simplify": (
        float | None,
        typer.Option(
            None,
            metavar="EPS",
            help="Simplification tolerance EPS in pixels (default 1 for images, 0 for "
            "GeoJSON); 0 = pixel-exact.",
        ),
    ),
    "frame": (
        FrameName | None,
        typer.Option(None, help="Coordinates of a ROS map: world (default) or pixel."),
    ),
    "method": (
        Method | None,
        typer.Option(
            None, help="Convex dissection method (default: the faster, see docs/dissection.md)."
        ),
    ),
    "close": (
        int,
        typer.Option(
            0,
            metavar="PX",
            help="Merge SLAM speckle: close the obstacles with a disc of PX pixels (only adds "
            "obstacle; also fills gaps narrower than about 2*PX). See docs/robustness.md.",
        ),
    ),
    "max_pixels": (
        int,
        typer.Option(
            _default_max_pixels(),
            metavar="N",
            help="Refuse images with more pixels than N, before decoding them (about 3.5 "
            "bytes of memory a pixel).",
        ),
    ),
    "max_vertices": (
        int,
        typer.Option(
            _default_max_vertices(),
            metavar="N",
            help="Refuse maps whose free space has more vertices than N, once traced or read "
            "(about 2.5 kB of memory a vertex; see docs/robustness.md).",
        ),
    ),
}


def build_kwargs(build: dict) -> dict:
    """BUILD_OPTIONS' values as ``build_map``'s keyword arguments (enums as their names)."""
    return {k: (v.value if isinstance(v, Enum) else v) for k, v in build.items()}


class Format(str, Enum):
    text = "text"
    json = "json"
    jsonl = "jsonl"
    csv = "csv"
    geojson = "geojson"


#: the goal and output options of get-goal, shared with plan
GOAL_OPTIONS: dict[str, tuple[type, object]] = {
    "goal": (
        list[str],
        point_option([], "--goal", help="A goal point, in the map's frame (repeatable)."),
    ),
    "goals_file": (
        str | None,
        typer.Option(
            None,
            "--goals",
            metavar="FILE|-",
            help="Goals, one 'x,y' or 'x y' per line ('#' comments), or - for stdin "
            "(from a pipe, each line is answered as soon as it is read).",
        ),
    ),
    "fmt": (
        Format,
        typer.Option(
            Format.text, "--format", help="Output format (default text).", show_default=False
        ),
    ),
    "encoding": (
        bool,
        flag("--encoding", help="Add each path's CDT encoding (its sequence of cells)."),
    ),
    "snap": (
        bool,
        flag(
            "--snap", help="Move goals outside free space to the nearest free point (and say so)."
        ),
    ),
    "quiet": (bool, QUIET_GOALS),
}

EXIT_CODES = """Exit code: 0 every goal answered and reachable; 3 some goal unreachable; 4 some goal
not in free space (outside the map, in an obstacle or unknown), also when some are unreachable;
2 bad input or usage. The other goals are still answered."""
