"""Map readers: every supported map file -> a `Source` (blocked raster or free-space polygons).

`read_source` picks the reader from the extension, or from the content when the extension says
nothing; each reader lives in its own module. Every bad-input error is a `CdtError` whose one
line starts with the file it is about.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.io.readers.files import detect_kind, read_file
from cdt_cli.io.readers.source import DEFAULT_MAX_PIXELS, Source

__all__ = ["DEFAULT_MAX_PIXELS", "KINDS", "Source", "detect_kind", "read_file", "read_source"]

KINDS = ("image", "ros", "movingai", "geojson")


def read_source(
    path: str | Path,
    *,
    occupied_thresh: float | None = None,
    free_thresh: float | None = None,
    negate: bool | None = None,
    unknown: str = "obstacle",
    frame: str | None = None,
    close: int = 0,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    crs: str | None = None,
) -> Source:
    """Read any supported map. Options left as None take the file's (or the default) values.

    Thresholds and negate apply to images and ROS maps only; ``frame`` is "pixel" or "world"
    (ROS maps; world is their default), a GeoJSON map is always in its own coordinates.
    ``close`` (pixels, rasters only) closes the blocked mask with a disc to merge speckle;
    a raster above ``max_pixels`` pixels is refused before its pixels are decoded.
    ``crs`` names a GeoJSON map's CRS (``cdt_cli.io.crs``), over the file's ``crs`` member.
    """
    from cdt_cli.geometry.occupancy import check_close
    from cdt_cli.io.readers.image import check_max_pixels

    if isinstance(path, np.ndarray):  # a map in memory: see input/array.py
        from cdt_cli.io.readers.array import read_array

        check_close(close)
        source = read_array(
            path,
            unknown=unknown,
            frame=frame,
            max_pixels=max_pixels,
            occupied_thresh=occupied_thresh,
            free_thresh=free_thresh,
            negate=negate,
        )
        return _closed(source, close) if close else source
    p = Path(path)
    try:
        check_max_pixels(max_pixels)
        check_close(close)
        data = read_file(p, max_pixels)
        kind = detect_kind(p, data)
        if close and kind == "geojson":
            raise CdtError("--close applies to raster maps, not to GeoJSON maps")
        if crs is not None and kind != "geojson":
            raise CdtError("--crs applies to GeoJSON maps (a raster's frame is its own)")
        options = {"occupied_thresh": occupied_thresh, "free_thresh": free_thresh, "negate": negate}
        source = _read_kind(kind, p, data, unknown, frame, max_pixels, options, crs)
        if close:
            source = _closed(source, close)
    except CdtError as e:
        raise CdtError(f"{p}: {e}") from None
    return source


def _read_kind(
    kind: str,
    p: Path,
    data: bytes,
    unknown: str,
    frame: str | None,
    max_pixels: int,
    options: dict,
    crs: str | None = None,
) -> Source:
    if kind == "image":
        from cdt_cli.io.readers.geotiff import read_geotiff
        from cdt_cli.io.readers.image import read_image

        georeferenced = read_geotiff(
            p, data, unknown=unknown, frame=frame, max_pixels=max_pixels, **options
        )
        if georeferenced is not None:  # a GeoTIFF with a georeference; else any image
            return georeferenced
        return read_image(p, data, unknown=unknown, frame=frame, max_pixels=max_pixels, **options)
    if kind == "ros":
        from cdt_cli.io.readers.ros_yaml import read_ros_yaml

        return read_ros_yaml(
            p, data, unknown=unknown, frame=frame, max_pixels=max_pixels, **options
        )
    _reject_raster_options(kind, options)
    if kind == "movingai":
        from cdt_cli.io.readers.movingai import read_movingai

        return read_movingai(p, data, unknown=unknown, frame=frame, max_pixels=max_pixels)
    from cdt_cli.io.readers.geojson import read_geojson

    return read_geojson(p, data, frame=frame, crs=crs)


def _closed(source: Source, radius: int) -> Source:
    """The source with its blocked mask closed (see ``occupancy.close_blocked``)."""
    from cdt_cli.geometry.occupancy import close_blocked

    blocked = close_blocked(source.occupied, radius)
    if blocked.all():
        raise CdtError(f"no free space left after --close {radius}")
    return replace(source, occupied=blocked, params={**source.params, "close": int(radius)})


def _reject_raster_options(kind: str, options: dict) -> None:
    """Grey-level options mean nothing for a grid of symbols or for polygons: say so."""
    given = [name for name, value in options.items() if value is not None]
    if given:
        what = "MovingAI maps" if kind == "movingai" else "GeoJSON maps"
        raise CdtError(f"{', '.join(given)} apply to images and ROS maps, not to {what}")
