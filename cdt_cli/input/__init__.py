"""Map readers: every supported map file -> a `Source` (blocked raster or free-space polygons).

`read_source` picks the reader from the extension, or from the content when the extension says
nothing; each reader lives in its own module. Every bad-input error is a `CdtError` whose one
line starts with the file it is about.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.frame import Frame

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
) -> Source:
    """Read any supported map. Options left as None take the file's (or the default) values.

    Thresholds and negate apply to images and ROS maps only; ``frame`` is "pixel" or "world"
    (ROS maps; world is their default), a GeoJSON map is always in its own coordinates.
    ``close`` (pixels, rasters only) closes the blocked mask with a disc to merge speckle;
    a raster above ``max_pixels`` pixels is refused before its pixels are decoded.
    """
    from cdt_cli.input.image import check_max_pixels
    from cdt_cli.occupancy import check_close

    if isinstance(path, np.ndarray):  # a map in memory: see input/array.py
        from cdt_cli.input.array import read_array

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
        options = {"occupied_thresh": occupied_thresh, "free_thresh": free_thresh, "negate": negate}
        source = _read_kind(kind, p, data, unknown, frame, max_pixels, options)
        if close:
            source = _closed(source, close)
    except CdtError as e:
        raise CdtError(f"{p}: {e}") from None
    return source


def read_file(p: Path, max_pixels: int = DEFAULT_MAX_PIXELS) -> bytes:
    """The bytes of a regular file (a device or pipe could be endless), errors as CdtError.

    An image's size is read from its first bytes, so an image above ``max_pixels`` is refused
    before the rest of the file is read.
    """
    from cdt_cli.input.image import HEADER_BYTES, check_pixels, image_size

    try:
        if p.exists() and not p.is_dir() and not p.is_file():
            raise CdtError("not a regular file")
        with p.open("rb") as f:
            head = f.read(HEADER_BYTES)
            size = image_size(head) if detect_kind(p, head) == "image" else None
            if size is not None:
                check_pixels(*size, max_pixels)
            return head + f.read()
    except FileNotFoundError:
        raise CdtError("no such file") from None
    except IsADirectoryError:
        raise CdtError("is a directory, not a map file") from None
    except OSError as e:
        raise CdtError(f"cannot read ({e.strerror or e})") from None


def _read_kind(
    kind: str,
    p: Path,
    data: bytes,
    unknown: str,
    frame: str | None,
    max_pixels: int,
    options: dict,
) -> Source:
    if kind == "image":
        from cdt_cli.input.image import read_image

        return read_image(p, data, unknown=unknown, frame=frame, max_pixels=max_pixels, **options)
    if kind == "ros":
        from cdt_cli.input.ros_yaml import read_ros_yaml

        return read_ros_yaml(
            p, data, unknown=unknown, frame=frame, max_pixels=max_pixels, **options
        )
    _reject_raster_options(kind, options)
    if kind == "movingai":
        from cdt_cli.input.movingai import read_movingai

        return read_movingai(p, data, unknown=unknown, frame=frame, max_pixels=max_pixels)
    from cdt_cli.input.geojson import read_geojson

    return read_geojson(p, data, frame=frame)


def _closed(source: Source, radius: int) -> Source:
    """The source with its blocked mask closed (see ``occupancy.close_blocked``)."""
    from cdt_cli.occupancy import close_blocked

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
