"""cdt render: a picture of a map's convex cells and cutlines (optionally a start and paths).

Parsed with argparse, like get-goal, because ``--goal X Y`` repeats (and Y may be negative).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cdt_cli.cli.options import ArgParser, add_goal_option, output_path, parse_point
from cdt_cli.errors import CdtError

MAX_PICTURE_SIDE = 20000
HELP = "Draw the map with its convex cells and cutlines, and optionally a start's plan."


def parser() -> argparse.ArgumentParser:
    p = ArgParser("cdt render", HELP)
    p.add_argument("file", metavar="FILE", type=Path, help="A .cdtmap file.")
    p.add_argument("-o", "--output", type=Path, required=True, help="The .png file to write.")
    p.add_argument(
        "--max-size",
        type=int,
        default=2000,
        help="Longest side of the picture, in pixels (default 2000).",
    )
    p.add_argument(
        "--init",
        dest="init_file",
        type=Path,
        metavar="INIT",
        help="A .cdtinit of this map: draw its start and encoding-set pieces (colour = root).",
    )
    add_goal_option(p, "Draw the optimal path to a goal (repeatable; needs --init).")
    p.add_argument(
        "--distance",
        action="store_true",
        help="The exact distance heatmap under the dissection (needs --init).",
    )
    view = p.add_mutually_exclusive_group()
    view.add_argument(
        "--crop",
        action="store_true",
        help="Show only the free space's bounding box (large SLAM maps are mostly unknown).",
    )
    view.add_argument(
        "--window",
        nargs=4,
        metavar=("X0", "Y0", "X1", "Y1"),
        help="Show only this box, two opposite corners in the map's frame.",
    )
    p.add_argument(
        "--style",
        choices=("full", "plain"),  # render.STYLES (not imported here: it loads OpenCV)
        default="full",
        help="full (default): cells, cutlines, pieces and a legend; plain: the map and paths.",
    )
    return p


def main(argv: list[str]) -> None:
    a = parser().parse_args(argv)
    view = "crop" if a.crop else a.window
    render(a.file, a.output, a.max_size, a.init_file, a.goal, a.distance, view, a.style)


def render(
    file: Path,
    output: Path,
    max_size: int,
    init_file: Path | None,
    goals: list[list[str]],
    distance: bool,
    view: str | list[str] | None = None,
    style: str = "full",
) -> None:
    """Render the map, or with an init its start, pieces, paths and distance field.

    ``view``: None (the whole map), "crop" (the free space's box) or four numbers (a window).
    """
    from cdt_cli.api import load_init, load_map
    from cdt_cli.render import render_plan, render_topology, write_png

    output_path(output, ".png", inputs=(file, init_file))
    if not 16 <= max_size <= MAX_PICTURE_SIDE:  # a 100000-pixel side would need ~30 GB
        raise CdtError(f"--max-size must be 16 to {MAX_PICTURE_SIDE} pixels, got {max_size}")
    points = [parse_point(g, "--goal") for g in goals]
    if init_file is None and (points or distance):
        raise CdtError("--goal and --distance need --init (a .cdtinit of this map)")
    if init_file is None:
        m = load_map(file)
        shape = m.meta.get("raster_shape")
        image = render_topology(
            m.topology, raster_shape=shape, max_size=max_size, window=_window(m, view), style=style
        )
    else:
        init = load_init(init_file, map_path=file)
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
    from cdt_cli.render import free_space_box

    if view is None:
        return None
    if view == "crop":
        return free_space_box(m.topology)
    x0, y0 = parse_point(view[:2], "--window")
    x1, y1 = parse_point(view[2:], "--window")
    if x0 == x1 or y0 == y1:
        raise CdtError(f"--window {x0:g} {y0:g} {x1:g} {y1:g} has no area")
    (a, b), (c, d) = m.to_local([[x0, y0], [x1, y1]]).tolist()
    return min(a, c), min(b, d), max(a, c), max(b, d)
