"""Map readers: every supported map file -> a `Source` (blocked raster or free-space polygons).

`read_source` picks the reader from the extension, or from the content when the extension says
nothing; each reader lives in its own module. Every bad-input error is a `CdtError` whose one
line starts with the file it is about.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.frame import Frame

if TYPE_CHECKING:
    import shapely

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
) -> Source:
    """Read any supported map. Options left as None take the file's (or the default) values.

    Thresholds and negate apply to images and ROS maps only; ``frame`` is "pixel" or "world"
    (ROS maps; world is their default), a GeoJSON map is always in its own coordinates.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except FileNotFoundError:
        raise CdtError(f"{p}: no such file") from None
    except IsADirectoryError:
        raise CdtError(f"{p}: is a directory, not a map file") from None
    except OSError as e:
        raise CdtError(f"{p}: cannot read ({e.strerror or e})") from None
    kind = detect_kind(p, data)
    options = {"occupied_thresh": occupied_thresh, "free_thresh": free_thresh, "negate": negate}
    try:
        if kind == "image":
            from cdt_cli.input.image import read_image

            return read_image(p, data, unknown=unknown, frame=frame, **options)
        if kind == "ros":
            from cdt_cli.input.ros_yaml import read_ros_yaml

            return read_ros_yaml(p, data, unknown=unknown, frame=frame, **options)
        _reject_raster_options(kind, options)
        if kind == "movingai":
            from cdt_cli.input.movingai import read_movingai

            return read_movingai(p, data, unknown=unknown, frame=frame)
        from cdt_cli.input.geojson import read_geojson

        return read_geojson(p, data, frame=frame)
    except CdtError as e:
        raise CdtError(f"{p}: {e}") from None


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
