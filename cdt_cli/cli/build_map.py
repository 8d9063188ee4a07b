"""cdt build-map: an occupancy image, ROS map YAML or GeoJSON -> a .cdtmap topology file."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import typer

from cdt_cli.cli.options import output_path, print_json, print_table, progress_printer
from cdt_cli.cli.params import BUILD_OPTIONS, JSON, QUIET, build_kwargs, output_option, with_options


@with_options(BUILD_OPTIONS, "build")
def build_map(
    source: Path = typer.Argument(
        ...,
        metavar="INPUT",
        help="Map: PNG/PGM/BMP/TIFF/JPEG image, ROS map YAML, MovingAI .map, or GeoJSON.",
        show_default=False,
    ),
    output: Path = output_option("The .cdtmap file to write."),
    quiet: bool = QUIET,
    json_out: bool = JSON,
    *,
    build: dict,
) -> None:
    """Build the convex-dissection topology of a map and save it (initialise once)."""
    from cdt_cli.api import build_map as build_from

    output_path(output, ".cdtmap", inputs=(source,))
    t0 = time.perf_counter()
    with progress_printer(quiet) as progress:
        m = build_from(source, progress=progress, **build_kwargs(build))
        t1 = time.perf_counter()
        progress(f"writing {output.name}")
        m.save(output)
    seconds = {
        **m.meta["seconds"],
        "write": time.perf_counter() - t1,
        "total": time.perf_counter() - t0,
    }
    for note in m.meta.get("notes", ()):
        if not quiet:
            print(f"cdt: note: {note}", file=sys.stderr)
    units = m.units
    params = m.meta["params"]
    if json_out:
        print_json(
            {
                "output": str(output),
                **m.meta["summary"],
                "seconds": seconds,
                "frame": m.frame.name,
                "crs": m.crs.name if m.crs else None,
                "units": units,
                "inflate": params["inflate"],
                "simplify": params["simplify"],
            }
        )
        return
    if quiet:
        return
    s = m.meta["summary"]
    simplify_units = "px" if m.meta.get("raster_shape") else units
    print_table(
        f"{output}: {s['cells']} convex cells, {s['cutlines']} cutlines",
        [
            ("components", s["components"]),
            ("holes (independent obstacles)", s["holes"]),
            ("vertices", s["vertices"]),
            ("reflex vertices", s["reflex_vertices"]),
            ("frame", m.frame.name),
            *((("crs", m.crs.describe()),) if m.crs else ()),
            ("inflate (robot radius)", f"{params['inflate']:.12g} {units}"),
            ("simplify", f"{params['simplify']:.12g} {simplify_units}"),
            *((f"time {k} (ms)", round(v * 1e3, 1)) for k, v in seconds.items()),
        ],
    )
