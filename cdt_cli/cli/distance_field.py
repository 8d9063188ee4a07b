"""cdt distance-field: the exact distance from the start at every pixel, as data or a picture."""

from __future__ import annotations

import io
import math
import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.cli.options import map_files, output_path
from cdt_cli.cli.params import NUMBER, InitArg, MapFile, output_option
from cdt_cli.errors import CdtError

FORMATS = {".npy": "NumPy array", ".tiff": "TIFF", ".tif": "TIFF", ".png": "heatmap picture"}


def distance_field(
    init_file: InitArg,
    output: Annotated[
        Path, output_option("The file to write: .npy, .tiff/.tif (float32) or .png.")
    ],
    scale: Annotated[
        float,
        typer.Option(
            metavar="S",
            click_type=NUMBER,
            help="Grid pixels per raster pixel (2: twice as fine, 0.5: half as fine).",
        ),
    ] = 1.0,
    resolution: Annotated[
        float | None,
        typer.Option(
            metavar="R",
            click_type=NUMBER,
            help="A vector (GeoJSON) map's cell size in map units (metres for lon/lat); default "
            "a round number near the map's extent / 1000.",
        ),
    ] = None,
    map_file: MapFile = None,
) -> None:
    """Write the exact distance from the start at every pixel centre of the map's grid.

    .npy (with a .npy.json sidecar: origin, step, frame, crs), .tiff: float32 in map units,
    inf where blocked or unreachable; a map in a world frame or a CRS gives a GeoTIFF (tie
    point, pixel scale, the CRS's EPSG code, GDAL_NODATA). .png: a heatmap of the same grid.
    """
    suffix = output.suffix.lower()
    sidecars = (sidecar_path(output),) if suffix == ".npy" else ()
    output_path(output, tuple(FORMATS), inputs=(init_file, map_file), also=sidecars)
    if not (math.isfinite(scale) and scale > 0):
        raise CdtError(f"--scale must be a positive number, got {scale:g}")
    if resolution is not None and not (math.isfinite(resolution) and resolution > 0):
        raise CdtError(f"--resolution must be a positive number, got {resolution:g}")
    from cdt_cli.api import load_init
    from cdt_cli.budget import check_field_pixels
    from cdt_cli.planning.field import distance_on_grid, field_georef, map_grid

    init = load_init(init_file, map_path=map_file)
    output_path(output, tuple(FORMATS), inputs=(init_file, *map_files(init.map)), also=sidecars)
    if init.map.meta.get("raster_shape"):
        if resolution is not None:
            raise CdtError("--resolution applies to vector maps; a raster's grid is its pixels")
    elif resolution is None:
        resolution = default_resolution(init.map)
    grid = map_grid(init.map, scale=scale, resolution=resolution, north_up=True)
    option = f"--scale {scale:g}" if resolution is None else f"--resolution {resolution:g}"
    check_field_pixels(*grid.shape, "picture" if suffix == ".png" else "data", option)
    t0 = time.perf_counter()
    if output.suffix.lower() == ".png":
        from cdt_cli.io.render import render_distance_field, write_png

        vector = not init.map.meta.get("raster_shape")
        image = render_distance_field(init, scale=scale, grid=grid if vector else None)
        write_png(output, image)
        what = f"{image.shape[1]}x{image.shape[0]} heatmap"
    else:
        field = distance_on_grid(init, grid)
        write_field(output, field, field_georef(init.map, grid))
        what = f"{field.shape[1]}x{field.shape[0]} float32 field"
    print(f"{output}: {what} in {time.perf_counter() - t0:.2f} s", file=sys.stdout)


def default_resolution(m) -> float:
    """A round cell size (1, 2 or 5 times a power of ten) near the map's extent / 1000."""
    x0, y0, x1, y1 = m.topology.bounds
    extent = max(x1 - x0, y1 - y0) * m.unit
    power = 10.0 ** math.floor(math.log10(extent / 1000))
    return max(k * power for k in (1, 2, 5) if k * power <= extent / 1000 * 1.0000001)


# GeoTIFF tags (GeoTIFF 1.0): pixel size, the tie of pixel (0, 0)'s corner to the map, keys.
MODEL_PIXEL_SCALE, MODEL_TIEPOINT, GEO_KEY_DIRECTORY = 33550, 33922, 34735
GEO_DOUBLE_PARAMS, GDAL_NODATA = 34736, 42113


def write_field(path: Path, field, georef: dict) -> None:
    """A float32 field written atomically: .npy with a ``.npy.json`` sidecar holding its grid,
    or TIFF (GeoTIFF tags when the grid is north up in a world frame or a CRS)."""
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
    """tifffile extratags georeferencing a north-up field (a world frame or a map with a
    CRS); none otherwise. GDAL_NODATA says that inf marks cells without a distance.

    Keys: a projected model (GTModelType 1), pixels as areas (GTRasterType 1), the CRS's EPSG
    code in ProjectedCSTypeGeoKey; without one (a ROS map, plane coordinates, a lon/lat map's
    local projection) a user-defined CRS (32767) in metres (9001), the local projection also
    spelled out in GeoDoubleParams (``_aeqd_keys``).
    """
    (ox, oy), (sx, sy) = georef["origin"], georef["step"]
    crs = georef.get("crs") or {}
    if georef["frame"]["name"] == "pixel" or not (sx > 0 > sy):
        return []
    keys = {1024: (0, 1), 1025: (0, 1), 3072: (0, crs.get("epsg") or 32767)}
    doubles: list[float] = []
    if not crs.get("epsg"):
        keys[3076] = (0, 9001)
        if crs.get("wkt"):
            doubles = _aeqd_keys(crs["wkt"], keys)
    directory = [1, 1, 0, len(keys)]
    for key in sorted(keys):  # GeoTIFF wants the keys in ascending order
        where, value = keys[key]
        directory += [key, where, 1, value]
    tags = [
        (MODEL_PIXEL_SCALE, "d", 3, (sx, -sy, 0.0), False),
        (MODEL_TIEPOINT, "d", 6, (0.0, 0.0, 0.0, ox, oy, 0.0), False),
        (GEO_KEY_DIRECTORY, "H", len(directory), tuple(directory), False),
        (GDAL_NODATA, "s", 0, "inf", False),
    ]
    if doubles:
        tags.append((GEO_DOUBLE_PARAMS, "d", len(doubles), tuple(doubles), False))
    return tags


def _geographic_epsg(geo) -> int:
    """A geographic CRS's EPSG code, axis order aside (OGC:CRS84 is EPSG:4326 lon first)."""
    from pyproj import CRS

    if geo.to_epsg():
        return geo.to_epsg()
    for code in (4326, 4269, 4267):  # the OGC CRS84, CRS83 and CRS27
        if CRS.from_epsg(code).equals(geo, ignore_axis_order=True):
            return code
    return 32767


def _aeqd_keys(wkt: str, keys: dict) -> list[float]:
    """GeoKeys of a lon/lat map's local azimuthal equidistant projection (user-defined,
    CT_AzimuthalEquidistant = 12, on the geographic CRS's EPSG code when it has one): added
    to ``keys``; returns the GeoDoubleParams they index."""
    from pyproj import CRS

    crs = CRS.from_wkt(wkt)
    params = {p.name: p.value for p in crs.coordinate_operation.params}
    keys[2048] = (0, _geographic_epsg(crs.geodetic_crs))  # GeographicTypeGeoKey
    keys[3074] = (0, 32767)  # ProjectionGeoKey: user-defined
    keys[3075] = (0, 12)  # ProjCoordTransGeoKey
    for k, key in enumerate((3082, 3083, 3088, 3089)):  # false E/N, centre lon/lat
        keys[key] = (GEO_DOUBLE_PARAMS, k)
    lon0 = float(params.get("Longitude of natural origin", 0.0))
    lat0 = float(params.get("Latitude of natural origin", 0.0))
    return [0.0, 0.0, lon0, lat0]
