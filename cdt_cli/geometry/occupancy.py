"""Occupancy: pixel values -> blocked mask, following nav2 map_server's rules exactly.

nav2 averages the colour channels (grey counts as three equal channels) into a shade in [0, 1];
in trinary mode an alpha channel is averaged in as a fourth channel (transparent pulls toward
dark), in scale mode any non-opaque pixel is unknown, raw mode ignores alpha and negate.
occ = 1 - shade (shade with negate); occupied if occ > occupied_thresh, free if
occ < free_thresh, unknown otherwise. Scale mode maps in-between values to a percentage
(rounded); any percentage above 0 is partial occupancy, which is not free, so it blocks.

The threshold test only depends on the integer channel sum, so it is evaluated once per
possible sum into a lookup table and applied with one compiled pass over the image: exact,
and no float copy of a huge image is made.
"""

from __future__ import annotations

import math

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry._occupancy import apply_table
from cdt_cli.parallel import for_row_bands

MODES = ("trinary", "scale", "raw")
UNKNOWN = ("obstacle", "free")
_MAXVAL = {np.dtype(np.uint8): 255, np.dtype(np.uint16): 65535}


def check_options(occupied_thresh: float, free_thresh: float, mode: str, unknown: str) -> None:
    """Raise CdtError for options map_server would misread or that make no sense."""
    for name, v in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise CdtError(f"{name} must be a number, got {v!r}")
        if not math.isfinite(v) or not 0.0 <= v <= 1.0:
            raise CdtError(f"{name} {v!r} is outside [0, 1]")
    if free_thresh >= occupied_thresh:
        raise CdtError(f"free_thresh {free_thresh} must be below occupied_thresh {occupied_thresh}")
    if mode not in MODES:
        raise CdtError(f"mode {mode!r} is not one of {', '.join(MODES)}")
    if unknown not in UNKNOWN:
        raise CdtError(f"unknown {unknown!r} is not one of {', '.join(UNKNOWN)}")


def _channels(image: np.ndarray) -> tuple[np.ndarray, int, bool, int]:
    """View as (H, W, C); return it with the number of colour channels, alpha flag, max value."""
    image = np.asarray(image)
    maxval = _MAXVAL.get(image.dtype)
    if maxval is None:
        raise CdtError(f"unsupported pixel type {image.dtype} (expected 8 or 16 bit)")
    if image.ndim == 2:
        image = image[:, :, None]
    if image.ndim != 3 or image.shape[2] not in (1, 2, 3, 4) or min(image.shape[:2]) == 0:
        raise CdtError(f"unsupported image shape {image.shape}")
    n_colour = 1 if image.shape[2] <= 2 else 3
    return image, n_colour, image.shape[2] in (2, 4), maxval


def shade_of(image: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Brightness in [0, 1] (mean of the colour channels) and alpha in [0, 1] (None if absent).

    float32: enough for display and analysis; `classify` does not go through it.
    """
    img, n_colour, has_alpha, maxval = _channels(image)
    colour = img[:, :, :n_colour]
    shade = colour.sum(axis=2, dtype=np.float32) / np.float32(n_colour * maxval)
    if not has_alpha:
        return shade, None
    return shade, img[:, :, n_colour].astype(np.float32) / np.float32(maxval)


def _blocked_table(
    n_channels: int,
    maxval: int,
    *,
    occupied_thresh: float,
    free_thresh: float,
    negate: bool,
    mode: str,
    unknown_blocks: bool,
) -> np.ndarray:
    """blocked[s] for every channel sum s of ``n_channels`` channels (grey counted three times)."""
    # Same operation order as map_server: mean of the channels, then scale to [0, 1].
    shade = np.arange(n_channels * maxval + 1, dtype=np.float64) / n_channels / maxval
    if mode == "raw":
        value = np.floor(shade * 255.0 + 0.5)  # std::round, half away from zero
        occupied = (value >= 1) & (value <= 100)
        unknown = value > 100
    else:
        occ = shade if negate else 1.0 - shade
        occupied = occ > occupied_thresh
        free = occ < free_thresh
        unknown = ~occupied & ~free
        if mode == "scale":  # in-between values are partial occupancy: blocked unless 0 %
            with np.errstate(over="ignore", invalid="ignore"):  # thresholds 1e-300 apart
                percent = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
            occupied, unknown = occupied | (unknown & (percent > 0)), np.zeros_like(unknown)
    return occupied | (unknown & unknown_blocks)


def classify(
    image: np.ndarray,
    *,
    occupied_thresh: float = 0.65,
    free_thresh: float = 0.25,
    negate: bool = False,
    mode: str = "trinary",
    unknown: str = "obstacle",
) -> np.ndarray:
    """(H, W) bool, True = blocked (occupied, or unknown when ``unknown="obstacle"``).

    ``image`` is uint8 or uint16, (H, W) grey, (H, W, 2) grey+alpha, (H, W, 3) colour or
    (H, W, 4) colour+alpha (channel order does not matter except alpha last).
    """
    check_options(occupied_thresh, free_thresh, mode, unknown)
    img, n_colour, has_alpha, maxval = _channels(image)
    unknown_blocks = unknown == "obstacle"
    alpha_mode = 0 if not has_alpha or mode == "raw" else (1 if mode == "trinary" else 2)
    # nav2 always sees three colour channels: a grey value counts three times.
    table = _blocked_table(
        3 + (alpha_mode == 1),
        maxval,
        occupied_thresh=float(occupied_thresh),
        free_thresh=float(free_thresh),
        negate=bool(negate),
        mode=mode,
        unknown_blocks=unknown_blocks,
    )
    img = np.ascontiguousarray(img)
    table = np.ascontiguousarray(table, dtype=np.uint8)
    out = np.empty(img.shape[:2], dtype=np.bool_)

    def band(rows: slice) -> None:
        args = (n_colour, 3 // n_colour, alpha_mode, maxval, table, unknown_blocks)
        apply_table(img[rows], *args, out[rows].view(np.uint8))

    for_row_bands(band, np.full(img.shape[0], img.shape[1] * img.shape[2]))
    return out


#: Largest --close radius: closing costs time in proportion to the disc's area, and a radius
#: this large already fills any gap a SLAM map's speckle leaves.
MAX_CLOSE_RADIUS = 64


def check_close(radius: int) -> None:
    """Refuse a closing radius that is not a whole number in [0, MAX_CLOSE_RADIUS]."""
    if isinstance(radius, bool) or not isinstance(radius, (int, np.integer)):
        raise CdtError(f"--close must be a whole number of pixels, got {radius!r}")
    if not 0 <= radius <= MAX_CLOSE_RADIUS:
        raise CdtError(f"--close {radius} is outside [0, {MAX_CLOSE_RADIUS}] pixels")


def close_blocked(blocked: np.ndarray, radius: int) -> np.ndarray:
    """Morphological closing of the blocked mask with a disc of ``radius`` pixels.

    Closing (dilate, then erode) is extensive: every blocked pixel stays blocked, so the free
    space only shrinks and plans stay conservative with respect to the original raster. It
    merges speckle (clusters of one-pixel obstacles) into few solid obstacles, and also fills
    free gaps narrower than about 2 * radius pixels. The image is padded with blocked pixels
    first, so that the erosion sees the outside of the map as obstacle and the border stays
    blocked, as everything outside the image is.
    """
    import cv2

    check_close(radius)
    if radius == 0:
        return blocked
    r = int(radius)
    pad = np.pad(blocked.view(np.uint8), 2 * r, constant_values=1)
    d = np.arange(-r, r + 1)
    disc = (d[:, None] ** 2 + d[None, :] ** 2 <= r * r).astype(np.uint8)  # symmetric, unlike
    # cv2's MORPH_ELLIPSE, which is what makes the closing extensive
    closed = cv2.morphologyEx(pad, cv2.MORPH_CLOSE, disc)
    return closed[2 * r : -2 * r, 2 * r : -2 * r].view(bool)
