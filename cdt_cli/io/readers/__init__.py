"""Map readers: every supported map file -> a `Source` (blocked raster or free-space polygons).

`read_source` picks the reader from the extension, or from the content when the extension says
nothing; each reader lives in its own module. Every bad-input error is a `CdtError` whose one
line starts with the file it is about.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame

if TYPE_CHECKING:
    import shapely

DEFAULT_MAX_PIXELS = 400_000_000  # 20000 x 20000; see docs/robustness.md for the memory it needs
KINDS = ("image", "ros", "movingai", "geojson")
_EXTENSIONS = {
    ".yaml": "ros",
    ".yml": "ros",
    ".map": "movingai",
    ".geojson": "geojson",
    ".json": "geojson",
}
_IMAGE_MAGIC = (
    b"\x89PNG",
    b"BM",
    b"II*\x00",
    b"MM\x00*",
    b"\xff\xd8\xff",
    b"P1",
    b"P2",
    b"P3",
    b"P4",
    b"P5",
    b"P6",
)


@dataclass
class Source:
    """A map as read: what is blocked (rasters) or what is free (GeoJSON), and its frame."""

    occupied: np.ndarray | None  # (H, W) bool, True = blocked; rasters only
    free_space: shapely.MultiPolygon | None  # GeoJSON only: valid free space, own coordinates
    frame: Frame  # pixel frame -> map frame (GeoJSON: identity, name "geojson")
    sha256: str  # of the input bytes (ROS: of the YAML bytes followed by the image bytes)
    params: dict  # resolved options that change the result
    path: str
    kind: str  # "image" | "ros" | "movingai" | "geojson"
    crs: dict | None = None  # ``cdt_cli.io.crs.MapCrs.to_dict()``; free_space is then planned
    notes: tuple[str, ...] = ()  # one-line remarks for the user (Z coordinates dropped, ...)
    pixel_metres: float | None = None  # a ROS map read in its pixel frame: metres a pixel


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


#: Largest file each text reader accepts: a map_server YAML is a few lines; a GeoJSON map is
#: parsed into Python objects about ten times its size.
MAX_TEXT_BYTES = {"ros": 1 << 20, "geojson": 256 << 20}
_GRID_SIZE = re.compile(rb"^\s*(height|width)\s+(\d{1,12})\s*$", re.M | re.I)


def read_file(p: Path, max_pixels: int = DEFAULT_MAX_PIXELS) -> bytes:
    """The bytes of a regular file (a device or pipe could be endless), errors as CdtError.

    Nothing is read beyond what the file's kind can need: an image's size is read from its
    header (wherever the format puts it) and checked against ``max_pixels`` before the rest
    is read, a binary PNM is read up to its last pixel, YAML and GeoJSON files have a size
    cap, and a file larger than its declared content can need is refused unread.
    """
    from cdt_cli.io.container import open_regular

    with open_regular(p, "a map file") as (fd, st):
        head = os.pread(fd, HEAD_BYTES, 0)
        kind = detect_kind(p, head)
        need = _bytes_needed(kind, fd, head, max_pixels)
        if st.st_size > need and not (kind == "image" and _is_raw_pnm(head)):
            raise CdtError(_too_large(kind, st.st_size, need))
        with open(fd, "rb", closefd=False) as f:
            return f.read(min(st.st_size, need))


#: Bytes read first, to tell the kind (and a grid's declared size); image headers that sit
#: further in (a TIFF directory, a JPEG frame after other segments) are read with a seek.
HEAD_BYTES = 1 << 16


def _too_large(kind: str, size: int, need: int) -> str:
    label = {"ros": "ROS map YAML", "geojson": "GeoJSON map"}.get(kind)
    if label is not None:
        return f"the file is {size:,} bytes; a {label} is at most {need:,}"
    return f"the file is {size:,} bytes, more than a {kind} map of its size can need ({need:,})"


def _is_raw_pnm(head: bytes) -> bool:
    """Binary PNM/PAM: its length is fixed by the header, so trailing bytes are just ignored."""
    return head[:1] == b"P" and head[1:2] in b"4567"


def _bytes_needed(kind: str, fd: int, head: bytes, max_pixels: int) -> int:
    """The most bytes a file of ``kind`` with this header can need."""
    if kind in MAX_TEXT_BYTES:
        return MAX_TEXT_BYTES[kind]
    if kind == "movingai":
        size = {k.lower(): int(v) for k, v in _GRID_SIZE.findall(head)}
        if len(size) == 2:
            return (size[b"width"] + 2) * size[b"height"] + len(head)
        return 2 * max_pixels + len(head)
    from cdt_cli.io.readers.image import check_pixels, file_reader, image_header

    header = image_header(file_reader(fd))
    if header is None:  # a format cv2 reads that we do not parse: decoded, then checked
        return min(8 * max_pixels, 1 << 31) + (1 << 20)
    check_pixels(header.width, header.height, max_pixels)
    if header.data_bytes is not None:
        return header.data_bytes
    # compressed or not, no real encoder spends more than twice the raw 16-bit RGBA size
    return 2 * (8 * header.width + 16) * header.height + (1 << 20)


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
        from cdt_cli.io.readers.image import read_image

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


def detect_kind(path: Path, data: bytes) -> str:
    """The reader for a file: by extension, else by its first bytes."""
    kind = _EXTENSIONS.get(path.suffix.lower())
    if kind is not None:
        return kind
    head = data[:64].lstrip()
    if data.startswith(_IMAGE_MAGIC):
        return "image"
    if head.startswith(b"{"):
        return "geojson"
    if head.startswith(b"type"):
        return "movingai"
    if b"image:" in data[:65536] and b"resolution:" in data[:65536]:
        return "ros"
    return "image"


def _reject_raster_options(kind: str, options: dict) -> None:
    """Grey-level options mean nothing for a grid of symbols or for polygons: say so."""
    given = [name for name, value in options.items() if value is not None]
    if given:
        what = "MovingAI maps" if kind == "movingai" else "GeoJSON maps"
        raise CdtError(f"{', '.join(given)} apply to images and ROS maps, not to {what}")
