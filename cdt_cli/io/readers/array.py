"""A map given as a numpy array (as scikit-fmm users have it): bool = blocked, or a grey image.

- ``bool`` (H, W): True = blocked, False = free; nothing else is read from it.
- ``uint8`` / ``uint16`` (H, W) (or with colour / alpha channels): an occupancy image, read
  exactly like an image file (nav2 thresholds, ``negate``, unknown as obstacle by default).

Row 0 is the top of the map (as in an image). The frame is the pixel frame unless a world frame
is given: ``frame={"origin": (x, y), "resolution": r}`` places the array like a ROS map
(the bottom-left corner at ``origin``, y up, ``r`` map units per cell); a ``Frame`` is used as is.
"""

from __future__ import annotations

import hashlib

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.io.readers.source import DEFAULT_MAX_PIXELS, Source


def read_array(
    array: np.ndarray,
    *,
    occupied_thresh: float | None = None,
    free_thresh: float | None = None,
    negate: bool | None = None,
    unknown: str = "obstacle",
    frame=None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> Source:
    """A `Source` from an in-memory array (see the module docstring for what it may hold)."""
    from cdt_cli.geometry.occupancy import check_options
    from cdt_cli.io.readers.image import (
        DEFAULT_FREE_THRESH,
        DEFAULT_OCCUPIED_THRESH,
        blocked_mask,
        check_pixels,
    )

    a = np.asarray(array)
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] not in (2, 3, 4)):
        raise CdtError(f"a map array must be (H, W) (or with 2-4 channels), got shape {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise CdtError(f"a map array must not be empty, got shape {a.shape}")
    check_pixels(a.shape[1], a.shape[0], max_pixels)
    fr = array_frame(frame, a.shape)
    if a.dtype == np.bool_:
        if a.ndim != 2:
            raise CdtError("a bool map array must be (H, W): True = blocked")
        given = [
            k
            for k, v in (
                ("occupied_thresh", occupied_thresh),
                ("free_thresh", free_thresh),
                ("negate", negate),
            )
            if v is not None
        ]
        if given:
            raise CdtError(f"{', '.join(given)} apply to grey arrays, not to a bool array")
        if a.all():
            raise CdtError("no free space (every cell is blocked)")
        blocked = np.ascontiguousarray(a)
        params = {"unknown": unknown}
    elif a.dtype in (np.uint8, np.uint16):
        params = {
            "occupied_thresh": DEFAULT_OCCUPIED_THRESH
            if occupied_thresh is None
            else occupied_thresh,
            "free_thresh": DEFAULT_FREE_THRESH if free_thresh is None else free_thresh,
            "negate": bool(negate),
            "mode": "trinary",
            "unknown": unknown,
        }
        check_options(params["occupied_thresh"], params["free_thresh"], "trinary", unknown)
        blocked = blocked_mask(np.ascontiguousarray(a), **params)
    else:
        raise CdtError(
            f"a map array must be bool (True = blocked) or uint8 / uint16 (an occupancy image), "
            f"got {a.dtype}"
        )
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(np.ascontiguousarray(a).tobytes())
    return Source(
        occupied=blocked,
        free_space=None,
        frame=fr,
        sha256=h.hexdigest(),
        params={**params, "frame": fr.name},
        path="<array>",
        kind="array",
    )


def array_frame(frame, shape: tuple) -> Frame:
    """The frame of an array map of ``shape``: pixel (None / "pixel"), ROS-like world, or a
    given Frame; a world frame must be representable pixel by pixel, as a YAML map's must."""
    from cdt_cli.io.readers.ros_yaml import check_world_extent, world_frame

    if frame is None or frame == "pixel":
        return Frame.identity("pixel")
    if isinstance(frame, Frame):
        check_world_extent(frame.origin, abs(frame.scale[0]), shape)
        return frame
    if isinstance(frame, dict) and set(frame) == {"origin", "resolution"}:
        try:
            (ox, oy), res = frame["origin"], float(frame["resolution"])
            ox, oy = float(ox), float(oy)
        except (TypeError, ValueError):
            raise CdtError(
                f"frame origin must be (x, y) and resolution a number: {frame}"
            ) from None
        if not (np.isfinite([ox, oy, res]).all() and res > 0):
            raise CdtError(f"frame origin must be finite and resolution positive: {frame}")
        return world_frame((ox, oy), res, shape)
    raise CdtError(
        "frame of an array map: None, 'pixel', a Frame, or {'origin': (x, y), 'resolution': r}"
    )
