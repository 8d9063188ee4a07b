"""cdt render: a picture of a map's convex cells and cutlines (optionally a start and paths)."""

from __future__ import annotations

from pathlib import Path

import typer

from cdt_cli.cli.options import output_path, parse_point
from cdt_cli.errors import CdtError


def render(
    file: Path = typer.Argument(..., metavar="FILE", help="A .cdtmap file."),
    output: Path = typer.Option(..., "--output", "-o", help="The .png file to write."),
    max_size: int = typer.Option(2000, help="Longest side of the picture, in pixels."),
    init_file: Path | None = typer.Option(
        None,
        "--init",
        metavar="INIT",
        help="A .cdtinit of this map: draw its start and encoding-set pieces (colour = root).",
    ),
    goals: list[str] = typer.Option(
        [],
        "--goal",
        metavar="X Y",
        help="Draw the optimal path to a goal (repeatable; needs --init). "
        "Write --goal X,Y when Y is negative.",
    ),
    distance: bool = typer.Option(
        False, "--distance", help="The exact distance heatmap under the dissection (--init)."
    ),
    rest: list[str] = typer.Argument(None, hidden=True, metavar="Y of --goal X Y"),
) -> None:
    """Draw the map with its convex cells and cutlines, and optionally a start's plan."""
    from cdt_cli.api import load_init, load_map
    from cdt_cli.render import render_plan, render_topology, write_png

    output_path(output, ".png")
    if max_size < 16:
        raise CdtError(f"--max-size must be at least 16 pixels, got {max_size}")
    points = goal_points(goals, rest or [])
    if init_file is None and (points or distance):
        raise CdtError("--goal and --distance need --init (a .cdtinit of this map)")
    if init_file is None:
        m = load_map(file)
        frame = m.frame if m.meta.get("raster_shape") else None
        image = render_topology(m.topology, frame=frame, max_size=max_size)
    else:
        init = load_init(init_file, map_path=file)
        results = init.get_goals(points) if points else []
        for r in results:
            if r.error:
                raise CdtError(r.error)
        image = render_plan(init, goals=results, distance=distance, max_size=max_size)
    write_png(output, image)
    print(f"{output}: {image.shape[1]}x{image.shape[0]} picture")


def goal_points(values: list[str], rest: list[str]) -> list[tuple[float, float]]:
    """The --goal points: "X,Y" in one word, or X with Y as the next free word (the option
    parser gives each --goal one value, so the Ys arrive as extra arguments, in order)."""
    ys = list(rest)
    points = []
    for v in values:
        parts = v.replace(",", " ").split()
        if len(parts) == 1:
            if not ys:
                raise CdtError(f"--goal needs two numbers X Y, got only {v}")
            parts.append(ys.pop(0))
        points.append(parse_point(parts, "--goal"))
    if ys:
        raise CdtError(f"unexpected extra arguments: {' '.join(ys)}")
    return points
