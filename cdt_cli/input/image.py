"""Raster images (PNG, PGM, BMP, TIFF, JPEG; 8/16 bit; grey, RGB, RGBA) in the pixel frame."""

from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.frame import Frame
from cdt_cli.input import Source
from cdt_cli.occupancy import check_options, classify

DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.25


def decode_image(data: bytes) -> np.ndarray:
    """Pixels exactly as stored (no colour conversion, no 16 -> 8 bit reduction)."""
    try:
        image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    except cv2.error:
        image = None
    if image is None:
        raise CdtError("not a readable image (PNG, PGM, BMP, TIFF or JPEG expected)")
    if image.dtype not in (np.uint8, np.uint16):
        raise CdtError(f"unsupported pixel type {image.dtype} (8 or 16 bit expected)")
    return image


def blocked_mask(
    image: np.ndarray,
    *,
    occupied_thresh: float,
    free_thresh: float,
    negate: bool,
    mode: str,
    unknown: str,
) -> np.ndarray:
    """Classify and refuse masks that cannot be what the user meant."""
    blocked = classify(
        image,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
        negate=negate,
        mode=mode,
        unknown=unknown,
    )
    if blocked.all():
        raise CdtError("no free space (every pixel is occupied or unknown)")
    if not blocked.any():
        raise CdtError("every pixel is free: inverted map? try --negate")
    return blocked


def pixel_frame(frame: str | None, kind: str) -> Frame:
    """The identity frame; a world frame needs a resolution and origin, which only a YAML has."""
    if frame not in (None, "pixel"):
        raise CdtError(f"frame {frame!r} is not available for {kind}: it is in the pixel frame")
    return Frame.identity("pixel")


def read_image(
    path: Path,
    data: bytes,
    *,
    occupied_thresh: float | None,
    free_thresh: float | None,
    negate: bool | None,
    unknown: str,
    frame: str | None,
) -> Source:
    params = {
        "occupied_thresh": DEFAULT_OCCUPIED_THRESH if occupied_thresh is None else occupied_thresh,
        "free_thresh": DEFAULT_FREE_THRESH if free_thresh is None else free_thresh,
        "negate": bool(negate),
        "mode": "trinary",
        "unknown": unknown,
    }
    check_options(params["occupied_thresh"], params["free_thresh"], "trinary", unknown)
    fr = pixel_frame(frame, "an image without a ROS YAML")
    blocked = blocked_mask(decode_image(data), **params)
    return Source(
        occupied=blocked,
        free_space=None,
        frame=fr,
        sha256=hashlib.sha256(data).hexdigest(),
        params={**params, "frame": fr.name},
        path=str(path),
        kind="image",
    )
