"""Coordinate frames: the affine map from the pixel frame of a raster to the frame a map is used in.

Every command reads and writes coordinates in the map's frame; the geometry is built in the
pixel frame (x right along columns, y down along rows). A frame is an axis-aligned affine map
with an isotropic scale, so lengths (robot radius, simplification tolerance) convert with a
single factor and Euclidean shortest paths are the same in both frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.tolerances import ISOTROPY

FRAME_NAMES = ("pixel", "world", "geojson")
_REAL = (int, float, np.integer, np.floating)


@dataclass(frozen=True)
class Frame:
    """Affine map pixel frame -> map frame.

    x = origin[0] + scale[0] * x_px, y = origin[1] + scale[1] * y_px.
    """

    name: str  # "pixel" | "world" | "geojson"
    origin: tuple[float, float]
    scale: tuple[float, float]  # world frame of a ROS map: (res, -res), origin (ox, oy + H*res)

    def __post_init__(self) -> None:
        # Validate here so that a Frame built directly is as trustworthy as one read from a file.
        if self.name not in FRAME_NAMES:
            raise CdtError(f"frame name {self.name!r} is not one of {', '.join(FRAME_NAMES)}")
        origin = _pair(self.origin, "origin")
        scale = _pair(self.scale, "scale")
        if scale[0] == 0.0 or scale[1] == 0.0:
            raise CdtError(f"frame scale {scale} has a zero component")
        if not math.isclose(abs(scale[0]), abs(scale[1]), rel_tol=ISOTROPY):
            raise CdtError(f"frame scale {scale} is not isotropic (|sx| must equal |sy|)")
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "scale", scale)

    @classmethod
    def identity(cls, name: str = "pixel") -> Frame:
        """The frame whose coordinates are the pixel coordinates themselves."""
        return cls(name, (0.0, 0.0), (1.0, 1.0))

    @classmethod
    def ros_world(cls, origin_x: float, origin_y: float, resolution: float, height: int) -> Frame:
        """map_server's world frame: the bottom-left image corner sits at the YAML origin, y up."""
        return cls("world", (origin_x, origin_y + height * resolution), (resolution, -resolution))

    def to_frame(self, xy_px: np.ndarray) -> np.ndarray:
        """Pixel-frame points (..., 2) -> map-frame points (float64)."""
        if self.origin == (0.0, 0.0) and self.scale == (1.0, 1.0):
            return np.asarray(xy_px, np.float64)
        return np.asarray(self.origin) + np.asarray(self.scale) * np.asarray(xy_px, np.float64)

    def to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Map-frame points (..., 2) -> pixel-frame points (float64)."""
        return (np.asarray(xy, np.float64) - np.asarray(self.origin)) / np.asarray(self.scale)

    def point_to_pixel(self, x: float, y: float) -> tuple[float, float]:
        """``to_pixel`` of one point in plain Python (the same float operations, bit for bit)."""
        return (x - self.origin[0]) / self.scale[0], (y - self.origin[1]) / self.scale[1]

    def length_to_pixels(self, length: float) -> float:
        """A length in map units (e.g. a robot radius in metres) as a length in pixels."""
        return float(length) / abs(self.scale[0])

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "origin": list(self.origin), "scale": list(self.scale)}

    @classmethod
    def from_dict(cls, d: dict) -> Frame:
        """Inverse of `to_dict`; raises CdtError on anything malformed (it comes from a file)."""
        if not isinstance(d, dict):
            raise CdtError(f"frame must be a mapping, got {type(d).__name__}")
        missing = [k for k in ("name", "origin", "scale") if k not in d]
        if missing:
            raise CdtError(f"frame is missing {', '.join(missing)}")
        if not isinstance(d["name"], str):
            raise CdtError(f"frame name must be a string, got {d['name']!r}")
        return cls(d["name"], d["origin"], d["scale"])


def _pair(value: Any, what: str) -> tuple[float, float]:
    """Two finite real numbers (bools and strings are not numbers here)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise CdtError(f"frame {what} must be two numbers, got {value!r}")
    out = []
    for v in value:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, _REAL):
            raise CdtError(f"frame {what} must be two numbers, got {value!r}")
        if not math.isfinite(v):
            raise CdtError(f"frame {what} {value!r} is not finite")
        out.append(float(v))
    return out[0], out[1]
