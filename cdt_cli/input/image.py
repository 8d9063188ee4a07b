"""Raster images (PNG, PGM, BMP, TIFF, JPEG; 8/16 bit; grey, RGB, RGBA) in the pixel frame."""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import struct
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.frame import Frame
from cdt_cli.input import DEFAULT_MAX_PIXELS, Source
from cdt_cli.occupancy import check_options, classify

DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.25
#: Bytes of a file enough to find its image size in the header.
HEADER_BYTES = 1 << 16
_PNM_TOKEN = re.compile(rb"(?:\s|#[^\n\r]*)*(\d+)")
_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}


def _pnm_size(head: bytes) -> tuple[int, int] | None:
    """P1-P6: width and height are the first two numbers after the magic (comments allowed)."""
    m1 = _PNM_TOKEN.match(head, 2)
    m2 = _PNM_TOKEN.match(head, m1.end()) if m1 else None
    return (int(m1[1]), int(m2[1])) if m2 else None


def _pam_size(head: bytes) -> tuple[int, int] | None:
    w = re.search(rb"^WIDTH\s+(\d+)", head, re.M)
    h = re.search(rb"^HEIGHT\s+(\d+)", head, re.M)
    return (int(w[1]), int(h[1])) if w and h else None


def _tiff_size(head: bytes) -> tuple[int, int] | None:
    """ImageWidth (256) and ImageLength (257) of the first directory (classic TIFF)."""
    end = "<" if head[:2] == b"II" else ">"
    (ifd,) = struct.unpack_from(end + "I", head, 4)
    (n,) = struct.unpack_from(end + "H", head, ifd)
    size: dict[int, int] = {}
    for k in range(n):
        tag, typ, _, value = struct.unpack_from(end + "HHI4s", head, ifd + 2 + 12 * k)
        if tag in (256, 257):
            fmt = "H" if typ == 3 else "I"
            (size[tag],) = struct.unpack_from(end + fmt, value)
    return (size[256], size[257]) if len(size) == 2 else None


def _jpeg_size(head: bytes) -> tuple[int, int] | None:
    """Walk the marker segments to the first start-of-frame."""
    i = 2
    while i + 9 <= len(head):
        if head[i] != 0xFF:
            return None
        marker = head[i + 1]
        if marker == 0xFF:  # fill byte
            i += 1
            continue
        if marker in _JPEG_SOF:
            h, w = struct.unpack_from(">HH", head, i + 5)
            return w, h
        (length,) = struct.unpack_from(">H", head, i + 2)
        i += 2 + length
    return None


def image_size(head: bytes) -> tuple[int, int] | None:
    """(width, height) from the first bytes of a PNG, BMP, PNM/PAM, TIFF or JPEG file.

    None when the format is another or the header is cut short: the caller then checks the
    decoded image instead. Reading the size first is what lets a small compressed file that
    would decode to gigabytes be refused before any pixel is allocated.
    """
    try:
        if head.startswith(b"\x89PNG\r\n\x1a\n") and head[12:16] == b"IHDR":
            return struct.unpack_from(">II", head, 16)
        if head.startswith(b"BM"):
            (dib,) = struct.unpack_from("<I", head, 14)
            if dib == 12:
                return struct.unpack_from("<HH", head, 18)
            w, h = struct.unpack_from("<ii", head, 18)
            return abs(w), abs(h)
        if head[:1] == b"P" and head[1:2] in b"123456" and len(head) > 2:
            return _pnm_size(head)
        if head.startswith(b"P7"):
            return _pam_size(head)
        if head.startswith((b"II*\x00", b"MM\x00*")):
            return _tiff_size(head)
        if head.startswith(b"\xff\xd8\xff"):
            return _jpeg_size(head)
    except (struct.error, KeyError):
        return None
    return None


def check_pixels(width: int, height: int, max_pixels: int) -> None:
    """Refuse a raster above the pixel budget, naming both numbers and the option."""
    if width * height > max_pixels:
        raise CdtError(
            f"{width} x {height} = {width * height:,} pixels is more than --max-pixels "
            f"{max_pixels:,} (raise it if the machine has the memory, about 3.5 bytes a pixel)"
        )


def check_max_pixels(max_pixels: int) -> None:
    if isinstance(max_pixels, bool) or not isinstance(max_pixels, (int, np.integer)):
        raise CdtError(f"--max-pixels must be a whole number, got {max_pixels!r}")
    if max_pixels < 1:
        raise CdtError(f"--max-pixels must be positive, got {max_pixels}")


@contextlib.contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """Collect what C libraries (libpng, libtiff) print on file descriptor 2.

    Their warnings would otherwise reach the user beside cdt's own one-line message; the
    captured text goes into that message instead.
    """
    out: list[str] = []
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        fd = 2
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield out
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            out.extend(tmp.read(4096).decode("utf-8", "replace").split())


def decode_image(data: bytes, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Pixels exactly as stored (no colour conversion, no 16 -> 8 bit reduction).

    The size is checked from the header before decoding when the format says it up front.
    """
    size = image_size(bytes(data[:HEADER_BYTES]))
    if size is not None:
        check_pixels(*size, max_pixels)
    with _captured_stderr() as noise:
        try:
            image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
        except cv2.error:
            image = None
    if image is None:
        why = f" ({' '.join(noise)[:120]})" if noise else ""
        raise CdtError(f"not a readable image (PNG, PGM, BMP, TIFF or JPEG expected){why}")
    check_pixels(image.shape[1], image.shape[0], max_pixels)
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
    max_pixels: int = DEFAULT_MAX_PIXELS,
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
    blocked = blocked_mask(decode_image(data, max_pixels), **params)
    return Source(
        occupied=blocked,
        free_space=None,
        frame=fr,
        sha256=hashlib.sha256(data).hexdigest(),
        params={**params, "frame": fr.name},
        path=str(path),
        kind="image",
    )
