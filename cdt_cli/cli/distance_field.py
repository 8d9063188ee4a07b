"""cdt distance-field: the exact distance from the start at every pixel, as data or a picture."""

from __future__ import annotations

import io
import math
import sys
import time
from pathlib import Path

import typer

from cdt_cli.cli.options import map_files, output_path
from cdt_cli.cli.params import MAP_FILE, output_option
from cdt_cli.errors import CdtError

FORMATS = {".npy": "NumPy array", ".tiff": "TIFF", ".tif": "TIFF", ".png": "heatmap picture"}


def distance_field(
    init_file: Path = typer.Argument(..., metavar="INIT", help="A .cdtinit file from set-init."),
    output: Path = output_option("The file to write: .npy, .tiff/.tif (float32) or .png."),
    scale: float = typer.Option(
        1.0, metavar="S", help="Grid pixels per raster pixel (2: twice as fine, 0.5: half as fine)."
    ),
    map_file: Path | None = MAP_FILE,
) -> None:
    """Write the exact distance from the start at every pixel centre of the map's raster.

    .npy (with a .npy.json sidecar: origin, step, frame), .tiff: float32 in map units, inf
    where blocked or unreachable; a world-frame map gives a GeoTIFF. .png: a heatmap.
    """
    suffix = output.suffix.lower()
    sidecars = (sidecar_path(output),) if suffix == ".npy" else ()
    output_path(output, tuple(FORMATS), inputs=(init_file, map_file), also=sidecars)
    if not (math.isfinite(scale) and scale > 0):
        raise CdtError(f"--scale must be a positive number, got {scale:g}")
    from cdt_cli.api import load_init

    init = load_init(init_file, map_path=map_file)
    output_path(output, tuple(FORMATS), inputs=(init_file, *map_files(init.map)), also=sidecars)
    check_field_size(init.map, scale, "picture" if suffix == ".png" else "data")
    t0 = time.perf_counter()
    if suffix == ".png":
        from cdt_cli.io.render import render_distance_field, write_png

        image = render_distance_field(init, scale=scale)
        write_png(output, image)
        what = f"{image.shape[1]}x{image.shape[0]} heatmap"
    else:
        from cdt_cli.planning.field import distance_on_grid, field_georef, map_grid

        grid = map_grid(init.map, scale=scale)
        field = distance_on_grid(init, grid)
        write_field(output, field, field_georef(init.map, grid))
        what = f"{field.shape[1]}x{field.shape[0]} float32 field"
    print(f"{output}: {what} in {time.perf_counter() - t0:.2f} s", file=sys.stdout)


def check_field_size(m, scale: float, kind: str) -> None:
    """Refuse a field above the memory budget before allocating it (``--scale 199``)."""
    from cdt_cli.budget import check_field_pixels
    from cdt_cli.planning.field import map_grid

    rows, cols = map_grid(m, scale=scale).shape
    check_field_pixels(rows, cols, kind, f"--scale {scale:g}")


# GeoTIFF tags (GeoTIFF 1.0): pixel size, the tie of pixel (0, 0)'s corner to the map, keys.
MODEL_PIXEL_SCALE, MODEL_TIEPOINT, GEO_KEY_DIRECTORY = 33550, 33922, 34735


def write_field(path: Path, field, georef: dict) -> None:
    """A float32 field written atomically: .npy with a ``.npy.json`` sidecar holding its grid,
    or TIFF (GeoTIFF tags when the map is in a world frame, whose y points up)."""
    import json

    import numpy as np

    from cdt_cli.io.container import atomic_write_bytes, atomic_write_pair

    field = np.ascontiguousarray(field, dtype=np.float32)
    if path.suffix.lower() == ".npy":
        buf = io.BytesIO()
        np.save(buf, field, allow_pickle=False)
        side = {**georef, "pixel": "value [r, c] is at origin + (c + 0.5, r + 0.5) * step"}
        text = (json.dumps(side, indent=1) + "\n").encode()
        atomic_write_pair(path, buf.getbuffer(), sidecar_path(path), text)
        return
    import tifffile

    buf = io.BytesIO()
    tifffile.imwrite(buf, field, extratags=geotiff_tags(georef))
    atomic_write_bytes(path, buf.getbuffer())


def sidecar_path(path: Path) -> Path:
    """``X.npy`` -> ``X.npy.json`` (never ``X.json``, which may be the map itself)."""
    return path.with_name(path.name + ".json")


def geotiff_tags(georef: dict) -> list[tuple]:
    """tifffile extratags georeferencing a north-up field (a world frame); none otherwise.

    Keys: a projected model (GTModelType 1) of a user-defined CRS (32767), pixels as areas
    (GTRasterType 1), linear unit metre (9001: a ROS map's unit).
    """
    (ox, oy), (sx, sy) = georef["origin"], georef["step"]
    if georef["frame"]["name"] != "world" or not (sx > 0 > sy):
        return []
    keys = (1, 1, 0, 4, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, 32767, 3076, 0, 1, 9001)
    return [
        (MODEL_PIXEL_SCALE, "d", 3, (sx, -sy, 0.0), False),
        (MODEL_TIEPOINT, "d", 6, (0.0, 0.0, 0.0, ox, oy, 0.0), False),
        (GEO_KEY_DIRECTORY, "H", len(keys), keys, False),
    ]
