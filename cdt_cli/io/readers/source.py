"""What every reader returns: a `Source`, and the pixel cap they all apply."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from cdt_cli.geometry.frame import Frame

if TYPE_CHECKING:
    import shapely

DEFAULT_MAX_PIXELS = 400_000_000  # 20000 x 20000; see docs/robustness.md for the memory it needs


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
