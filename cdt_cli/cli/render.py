"""cdt render: a picture of a map's convex cells and cutlines (optionally a start and paths)."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.cli.options import map_files, output_path
from cdt_cli.cli.params import POINT, WHOLE, WINDOW, Point, output_option, usage_error
from cdt_cli.errors import CdtError

MAX_PICTURE_SIDE = 20000


class Style(str, Enum):  # render.STYLES (not imported here: it loads OpenCV)
    full = "full"
    plain = "plain"


def render(
    file: Annotated[
        Path, typer.Argument(metavar="FILE", help="A .cdtmap file.", show_default=False)
    ],
    output: Annotated[Path, output_option("The .png file to write.")],
    max_size: Annotated[
        int,
        typer.Option(
            "--max-size",
            metavar="PX",
            click_type=WHOLE,
            help="Longest side of the picture, in pixels.",
        ),
    ] = 2000,
    init_file: Annotated[
        Path | None,
        typer.Option(
            "--init",
            metavar="INIT",
            help="A .cdtinit of this map: draw its start and encoding-set pieces (colour = root).",
        ),
    ] = None,
    goals: Annotated[
        list[Point],
        typer.Option(
            "--goal",
            click_type=POINT,
            metavar="X Y",
            help="Draw the optimal path to a goal (repeatable; needs --init).",
            show_default=False,
        ),
    ] = [],  # noqa: B006 (typer's default, never mutated)
    distance: Annotated[
        bool,
        typer.Option(
            "--distance",
            help="The exact distance heatmap under the dissection (needs --init).",
            show_default=False,
        ),
    ] = False,
    crop: Annotated[
        bool,
        typer.Option(
            "--crop",
            help="Show only the free space's bounding box (large SLAM maps are mostly unknown).",
            show_default=False,
        ),
    ] = False,
    window: Annotated[
        Point | None,
        typer.Option(
            "--window",
            click_type=WINDOW,
            metavar="X0 Y0 X1 Y1",
            help="Show only this box, two opposite corners in the map's frame.",
            show_default=False,
        ),
    ] = None,
    style: Annotated[
        Style,
        typer.Option(
            help="full (default): cells, cutlines, pieces and a legend; plain: the map and paths.",
            show_default=False,
        ),
    ] = Style.full,
) -> None:
    """Draw the map with its convex cells and cutlines, and optionally a start's plan."""
    if crop and window is not None:
        raise usage_error("--crop and --window exclude each other")
    draw(
        file, output, max_size, init_file, goals, distance, "crop" if crop else window, style.value
    )


def draw(
    file: Path,
    output: Path,
    max_size: int,
    init_file: Path | None,
    points: list[tuple[float, float]],
    distance: bool,
    view: str | tuple | None = None,
    style: str = "full",
) -> None:
    """Render the map, or with an init its start, pieces, paths and distance field.

    ``view``: None (the whole map), "crop" (the free space's box) or (x0, y0, x1, y1).
    """
    from cdt_cli.api import load_init, load_map
    from cdt_cli.io.render import is_north_up, render_plan, render_topology, write_png

    output_path(output, ".png", inputs=(file, init_file))
    if not 16 <= max_size <= MAX_PICTURE_SIDE:  # a 100000-pixel side would need ~30 GB
        raise CdtError(f"--max-size must be 16 to {MAX_PICTURE_SIDE} pixels, got {max_size}")
    if distance:  # the heatmap's colour passes, at most max_size square, before allocating
        from cdt_cli.budget import check_field_pixels

        check_field_pixels(max_size, max_size, "picture", f"--max-size {max_size}")
    if init_file is None and (points or distance):
        raise CdtError("--goal and --distance need --init (a .cdtinit of this map)")
    if init_file is None:
        m = load_map(file)
        output_path(output, ".png", inputs=map_files(m))
        shape = m.meta.get("raster_shape")
        image = render_topology(
            m.topology,
            raster_shape=shape,
            max_size=max_size,
            window=_window(m, view),
            style=style,
            north_up=is_north_up(m.frame),
            scale_bar=None if m.frame.name == "pixel" else (m.unit, m.units),
        )
    else:
        init = load_init(init_file, map_path=file)
        output_path(output, ".png", inputs=map_files(init.map))
        results = init.get_goals(points) if points else []
        for r in results:
            if r.error:
                raise CdtError(r.error)
        image = render_plan(
            init,
            goals=results,
            distance=distance,
            max_size=max_size,
            window=_window(init.map, view),
            style=style,
        )
    write_png(output, image)
    print(f"{output}: {image.shape[1]}x{image.shape[0]} picture")


def _window(m, view) -> tuple[float, float, float, float] | None:
    """The box to show, in topology coordinates (a --window is given in the map's frame)."""
    from cdt_cli.io.render import free_space_box

    if view is None:
        return None
    if view == "crop":
        return free_space_box(m.topology)
    x0, y0, x1, y1 = view
    if x0 == x1 or y0 == y1:
        raise CdtError(f"--window {x0:g} {y0:g} {x1:g} {y1:g} has no area")
    (a, b), (c, d) = m.to_local([[x0, y0], [x1, y1]]).tolist()
    return min(a, c), min(b, d), max(a, c), max(b, d)
