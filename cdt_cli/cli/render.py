"""cdt render: a picture of a map's convex cells and cutlines (optionally a start and paths)."""

from __future__ import annotations

from pathlib import Path

import typer

from cdt_cli.cli.options import output_path


def render(
    file: Path = typer.Argument(..., metavar="FILE", help="A .cdtmap file."),
    output: Path = typer.Option(..., "--output", "-o", help="The .png file to write."),
    max_size: int = typer.Option(2000, help="Longest side of the picture, in pixels."),
) -> None:
    """Draw the map with its convex cells and cutlines."""
    from cdt_cli.api import load_map
    from cdt_cli.render import render_topology, write_png

    output_path(output, ".png")
    m = load_map(file)
    image = render_topology(
        m.topology, frame=m.frame if _has_raster(m) else None, max_size=max_size
    )
    write_png(output, image)
    print(f"{output}: {image.shape[1]}x{image.shape[0]} picture")


def _has_raster(m) -> bool:
    return bool(m.meta.get("raster_shape"))
