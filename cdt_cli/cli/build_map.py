"""cdt build-map: an occupancy image, ROS map YAML or GeoJSON -> a .cdtmap topology file."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated

from cdt_cli.budget import DEFAULT_MAX_VERTICES
from cdt_cli.cli.options import output_path, print_json, print_table, progress_printer
from cdt_cli.cli.params import (
    Close,
    Crs,
    FrameOption,
    FreeThresh,
    Inflate,
    Json,
    MapInput,
    MaxPixels,
    MaxVertices,
    MethodOption,
    Negate,
    OccupiedThresh,
    Quiet,
    Simplify,
    Unknown,
    UnknownOption,
    build_kwargs,
    output_option,
)
from cdt_cli.io.readers import DEFAULT_MAX_PIXELS


def build_map(
    source: MapInput,
    output: Annotated[Path, output_option("The .cdtmap file to write.")],
    quiet: Quiet = False,
    json_out: Json = False,
    occupied_thresh: OccupiedThresh = None,
    free_thresh: FreeThresh = None,
    negate: Negate = None,
    unknown: UnknownOption = Unknown.obstacle,
    inflate: Inflate = 0.0,
    simplify: Simplify = None,
    frame: FrameOption = None,
    crs: Crs = None,
    method: MethodOption = None,
    close: Close = 0,
    max_pixels: MaxPixels = DEFAULT_MAX_PIXELS,
    max_vertices: MaxVertices = DEFAULT_MAX_VERTICES,
) -> None:
    """Build the convex-dissection topology of a map and save it (initialise once)."""
    from cdt_cli.api import build_map as build_from

    build = build_kwargs(locals())
    output_path(output, ".cdtmap", inputs=(source,))
    t0 = time.perf_counter()
    with progress_printer(quiet) as progress:
        m = build_from(source, progress=progress, **build)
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
            *((("steiner points", s["steiner_points"]),) if s.get("steiner_points") else ()),
            ("reflex vertices", s["reflex_vertices"]),
            ("frame", m.frame.name),
            *((("crs", m.crs.describe()),) if m.crs else ()),
            ("inflate (robot radius)", f"{params['inflate']:.12g} {units}"),
            ("simplify", f"{params['simplify']:.12g} {simplify_units}"),
            *((f"time {k} (ms)", round(v * 1e3, 1)) for k, v in seconds.items()),
        ],
    )
