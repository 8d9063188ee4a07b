"""cdt distance-field: the exact distance from the start at every pixel, as data or a picture."""

from __future__ import annotations

import io
import math
import sys
import time
from pathlib import Path

import typer

from cdt_cli.cli.options import output_path
from cdt_cli.errors import CdtError

FORMATS = {".npy": "NumPy array", ".tiff": "TIFF", ".tif": "TIFF", ".png": "heatmap picture"}


def distance_field(
    init_file: Path = typer.Argument(..., metavar="INIT", help="A .cdtinit file from set-init."),
    output: Path = typer.Option(
        ..., "--output", "-o", help="The file to write: .npy, .tiff/.tif (float32) or .png."
    ),
    scale: float = typer.Option(
        1.0, help="Grid pixels per raster pixel (2: twice as fine, 0.5: half as fine)."
    ),
    map_file: Path | None = typer.Option(
        None, "--map", help="The .cdtmap, if it has moved since set-init."
    ),
) -> None:
    """Write the exact distance from the start at every pixel centre of the map's raster.

    .npy, .tiff: float32 in map units, inf where blocked or unreachable. .png: a heatmap.
    """
    suffix = output.suffix.lower()
    output_path(output, tuple(FORMATS), inputs=(init_file, map_file))
    if not (math.isfinite(scale) and scale > 0):
        raise CdtError(f"--scale must be a positive number, got {scale:g}")
    from cdt_cli.api import load_init

    init = load_init(init_file, map_path=map_file)
    check_field_size(init.map, scale)
    t0 = time.perf_counter()
    if suffix == ".png":
        from cdt_cli.render import render_distance_field, write_png

        image = render_distance_field(init, scale=scale)
        write_png(output, image)
        what = f"{image.shape[1]}x{image.shape[0]} heatmap"
    else:
        from cdt_cli.distance import distance_field as field_of

        field = field_of(init, scale=scale)
        write_field(output, field)
        what = f"{field.shape[1]}x{field.shape[0]} float32 field"
    print(f"{output}: {what} in {time.perf_counter() - t0:.2f} s", file=sys.stdout)


def check_field_size(m, scale: float) -> None:
    """Refuse a field above the pixel budget before allocating it (``--scale 1000``)."""
    from cdt_cli.distance import map_grid
    from cdt_cli.input import DEFAULT_MAX_PIXELS

    rows, cols = map_grid(m, scale=scale).shape
    if rows * cols > DEFAULT_MAX_PIXELS:
        raise CdtError(
            f"--scale {scale:g} makes a {rows} x {cols} field, more than "
            f"{DEFAULT_MAX_PIXELS:,} pixels (lower --scale)"
        )


def write_field(path: Path, field) -> None:
    """A float32 field as .npy or TIFF, written atomically."""
    import numpy as np

    from cdt_cli.formats.container import atomic_write_bytes

    field = np.ascontiguousarray(field, dtype=np.float32)
    if path.suffix.lower() == ".npy":
        buf = io.BytesIO()
        np.save(buf, field, allow_pickle=False)
        atomic_write_bytes(path, buf.getbuffer())
        return
    import cv2

    ok, enc = cv2.imencode(".tiff", field)
    if not ok:
        raise CdtError(f"cannot encode a {field.shape} field as TIFF")
    atomic_write_bytes(path, enc.tobytes())
