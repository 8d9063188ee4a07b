"""GeoTIFF occupancy rasters: a georeferenced mask, grey image or occupancy raster, placed in
its CRS (read with tifffile, already a dependency; GDAL is not needed).

A TIFF with a ModelTiepointTag and a ModelPixelScaleTag is planned in its world frame: x right,
y up (north), the tie point placing the raster (PixelIsArea, or PixelIsPoint moved by half a
pixel), square pixels. Its ProjectedCSTypeGeoKey names its CRS (recorded, so fields and
exports carry the EPSG code). A geographic raster (degrees a pixel) has no square pixels on the
ground and is refused. The band is read as:

- integers holding only 0 and 1: a mask, 1 = blocked;
- floats: an occupancy in [0, 1] (a probability or normalised cost), thresholded as nav2 does
  (occupied above ``occupied_thresh``, free below ``free_thresh``, else unknown);
- other 8/16-bit images: like any image (shade = 1 - occupancy, ``negate``).

GDAL_NODATA pixels (and NaN) are unknown.
"""

from __future__ import annotations

import hashlib
import io
import math
from pathlib import Path

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.io.readers.source import Source

MODEL_PIXEL_SCALE, MODEL_TIEPOINT, MODEL_TRANSFORMATION = 33550, 33922, 34264
GEO_KEY_DIRECTORY, GDAL_NODATA = 34735, 42113
_TIFF_MAGIC = (b"II*\x00", b"MM\x00*")


def read_geotiff(
    path: Path,
    data: bytes,
    *,
    occupied_thresh: float | None,
    free_thresh: float | None,
    negate: bool | None,
    unknown: str,
    frame: str | None,
    max_pixels: int,
) -> Source | None:
    """The Source of a georeferenced TIFF; None for a TIFF without georeference (read then as
    a plain image)."""
    if not data.startswith(_TIFF_MAGIC):
        return None
    import tifffile

    from cdt_cli.geometry.occupancy import check_options
    from cdt_cli.io.readers.image import (
        DEFAULT_FREE_THRESH,
        DEFAULT_OCCUPIED_THRESH,
        blocked_mask,
        check_pixels,
    )

    try:
        tif = tifffile.TiffFile(io.BytesIO(data))
        tags = {t.code: t.value for t in tif.pages[0].tags.values()}
    except Exception:  # noqa: BLE001 - any damage: the image reader then says what it is
        return None
    with tif:
        if MODEL_TIEPOINT not in tags or MODEL_PIXEL_SCALE not in tags:
            return None
        page = tif.pages[0]
        h, w = page.shape[:2]
        check_pixels(w, h, max_pixels)
        try:
            band = page.asarray()
        except Exception as e:  # noqa: BLE001 - a damaged strip of an untrusted file
            raise CdtError(f"not a readable GeoTIFF ({type(e).__name__})") from None
    if frame not in (None, "world", "pixel"):
        raise CdtError(f"frame {frame!r} is not available for a GeoTIFF (world or pixel)")
    keys = _geokeys(tags.get(GEO_KEY_DIRECTORY, ()))
    fr, crs = _placement(tags, keys) if frame != "pixel" else (Frame.identity("pixel"), None)
    ot = DEFAULT_OCCUPIED_THRESH if occupied_thresh is None else occupied_thresh
    ft = DEFAULT_FREE_THRESH if free_thresh is None else free_thresh
    params = {"occupied_thresh": ot, "free_thresh": ft, "negate": bool(negate)}
    params |= {"mode": "trinary", "unknown": unknown}
    check_options(ot, ft, "trinary", unknown)
    band = band[..., 0] if band.ndim == 3 and band.dtype.kind == "f" else band
    nodata = _nodata(tags.get(GDAL_NODATA))
    missing = np.zeros(band.shape[:2], bool) if nodata is None else band == nodata
    if band.dtype.kind == "f":
        missing |= np.isnan(band)
        occ = np.where(missing, 0.0, band.astype(np.float64))
        if (occ < 0).any() or (occ > 1).any():
            raise CdtError("a float GeoTIFF band must hold an occupancy in [0, 1]")
        blocked = _thresholded(occ, ot, ft, missing, unknown)
    elif band.ndim == 2 and band.dtype.kind in "iub" and np.isin(band[~missing], (0, 1)).all():
        blocked = _thresholded(band.astype(np.float64), 0.5, 0.5, missing, unknown)
        params = {"unknown": unknown, "mask": True}
    elif band.dtype in (np.uint8, np.uint16):
        blocked = blocked_mask(np.ascontiguousarray(band), **params)
        blocked |= missing & (unknown == "obstacle")
    else:
        raise CdtError(f"unsupported GeoTIFF band type {band.dtype} (mask, 8/16 bit or float)")
    if blocked.all():
        raise CdtError("no free space (every pixel is blocked)")
    return Source(
        occupied=np.ascontiguousarray(blocked),
        free_space=None,
        frame=fr,
        sha256=hashlib.sha256(data).hexdigest(),
        params={**params, "frame": fr.name},
        path=str(path),
        kind="image",
        crs=crs,
    )


def _thresholded(occ, ot: float, ft: float, missing, unknown: str) -> np.ndarray:
    """Blocked pixels of an occupancy band: occupied, or unknown counted as obstacle."""
    unsure = missing | ((occ <= ot) & (occ >= ft))
    return (occ > ot) & ~missing | (unsure & (unknown == "obstacle"))


def _geokeys(directory) -> dict[int, int]:
    """The GeoKeys held in the directory itself (codes, not the double or ASCII params)."""
    d = list(directory)
    return {d[i]: d[i + 3] for i in range(4, len(d) - 3, 4) if d[i + 1] == 0}


def _nodata(text) -> float | None:
    if text is None:
        return None
    try:
        return float(str(text).strip("\x00 "))
    except ValueError:
        raise CdtError(f"GDAL_NODATA {str(text)[:40]!r} is not a number") from None


def _placement(tags: dict, keys: dict[int, int]):
    """(frame, crs) of a georeferenced raster: its world frame and its projected CRS."""
    if MODEL_TRANSFORMATION in tags:
        raise CdtError("a rotated or sheared GeoTIFF (ModelTransformationTag) is not supported")
    sx, sy = (float(v) for v in tags[MODEL_PIXEL_SCALE][:2])
    i, j, _, x, y, _ = (float(v) for v in tags[MODEL_TIEPOINT][:6])
    if not all(math.isfinite(v) for v in (sx, sy, x, y)) or not (sx > 0 and sy > 0):
        raise CdtError(f"GeoTIFF pixel scale {sx}, {sy} must be positive numbers")
    if sx != sy:
        raise CdtError(f"GeoTIFF pixels are not square ({sx:.12g} x {sy:.12g} map units)")
    if keys.get(1025) == 2:  # PixelIsPoint: the tie point is the pixel's centre
        i, j = i + 0.5, j + 0.5  # raster point (i, j) is the area point (i + 0.5, j + 0.5)
    fr = Frame("world", (x - i * sx, y + j * sy), (sx, -sy))
    if keys.get(1024) == 2 or (2048 in keys and 3072 not in keys):
        raise CdtError(
            "a GeoTIFF in a geographic CRS (degrees a pixel) has no square pixels on the "
            "ground: reproject it to a projected CRS (gdalwarp -t_srs EPSG:...)"
        )
    code = keys.get(3072)
    if code is None or code == 32767:
        return fr, None
    from cdt_cli.io.crs import projected_crs

    return fr, projected_crs(f"EPSG:{code}").to_dict()
