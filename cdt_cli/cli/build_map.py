"""cdt build-map: an occupancy image, ROS map YAML or GeoJSON -> a .cdtmap topology file."""

from __future__ import annotations

import time
from enum import Enum
from pathlib import Path

import typer

from cdt_cli.cli.options import JSON, QUIET, output_path, print_json, print_table, progress_printer
from cdt_cli.input import DEFAULT_MAX_PIXELS


class Unknown(str, Enum):
    obstacle = "obstacle"
    free = "free"


class FrameName(str, Enum):
    pixel = "pixel"
    world = "world"


class Method(str, Enum):
    hm = "hm"
    authors = "authors"


def build_map(
    source: Path = typer.Argument(
        ...,
        metavar="INPUT",
        help="Map: PNG/PGM/BMP/TIFF/JPEG image, ROS map YAML, MovingAI .map, or GeoJSON.",
        show_default=False,
    ),
    output: Path = typer.Option(..., "--output", "-o", help="The .cdtmap file to write."),
    occupied_thresh: float = typer.Option(
        None, help="Occupied if occupancy > this (default 0.65, or the YAML's)."
    ),
    free_thresh: float = typer.Option(
        None, help="Free if occupancy < this (default 0.25, or the YAML's)."
    ),
    negate: bool = typer.Option(
        None, "--negate/--no-negate", help="White is occupied (default: the YAML's, else no)."
    ),
    unknown: Unknown = typer.Option(Unknown.obstacle, help="How unknown cells count."),
    inflate: float = typer.Option(
        0.0, help="Robot radius R: grow obstacles by a disc of radius R, in the map's units."
    ),
    simplify: float = typer.Option(
        None,
        help="Simplification tolerance EPS in pixels "
        "(default 1 for images, 0 for GeoJSON); 0 = pixel-exact.",
    ),
    frame: FrameName = typer.Option(
        None, help="Coordinates of a ROS map: world (default) or pixel."
    ),
    method: Method = typer.Option(
        None, help="Convex dissection method (default: the faster, see docs/dissection.md)."
    ),
    close: int = typer.Option(
        0,
        metavar="PX",
        help="Merge SLAM speckle: close the obstacles with a disc of PX pixels (only adds "
        "obstacle; also fills gaps narrower than about 2*PX). See docs/robustness.md.",
    ),
    max_pixels: int = typer.Option(
        DEFAULT_MAX_PIXELS,
        metavar="N",
        help="Refuse images with more pixels than N, before decoding them "
        "(about 3.5 bytes of memory a pixel).",
    ),
    quiet: bool = QUIET,
    json_out: bool = JSON,
) -> None:
    """Build the convex-dissection topology of a map and save it (initialise once)."""
    from cdt_cli.api import build_map as build

    output_path(output, ".cdtmap", inputs=(source,))
    t0 = time.perf_counter()
    m = build(
        source,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
        negate=negate,
        unknown=unknown.value,
        frame=frame.value if frame else None,
        simplify=simplify,
        inflate=inflate,
        method=method.value if method else None,
        close=close,
        max_pixels=max_pixels,
        progress=progress_printer(quiet),
    )
    t1 = time.perf_counter()
    m.save(output)
    seconds = {
        **m.meta["seconds"],
        "write": time.perf_counter() - t1,
        "total": time.perf_counter() - t0,
    }
    if json_out:
        print_json(
            {"output": str(output), **m.meta["summary"], "seconds": seconds, "frame": m.frame.name}
        )
        return
    s = m.meta["summary"]
    print_table(
        f"{output}: {s['cells']} convex cells, {s['cutlines']} cutlines",
        [
            ("components", s["components"]),
            ("holes (independent obstacles)", s["holes"]),
            ("vertices", s["vertices"]),
            ("reflex vertices", s["reflex_vertices"]),
            ("frame", m.frame.name),
            *((f"time {k} (ms)", round(v * 1e3, 1)) for k, v in seconds.items()),
        ],
    )
