"""Raster images (PNG, PGM, BMP, TIFF, JPEG; 8/16 bit; grey, RGB, RGBA) in the pixel frame."""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import struct
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.occupancy import check_options, classify
from cdt_cli.io.readers.source import DEFAULT_MAX_PIXELS, Source

DEFAULT_OCCUPIED_THRESH = 0.65
DEFAULT_FREE_THRESH = 0.25
#: Bytes of a run of JPEG fill bytes (0xFF) skipped per read.
_FILL_CHUNK = 1 << 16
#: A PNM/PAM header longer than this (comments) is refused: no real file has one.
_PNM_HEADER_MAX = 1 << 20
#: Marker segments walked before a JPEG's frame header; real files have a few dozen.
_JPEG_MAX_SEGMENTS = 1 << 16
_SIZE_DIGITS = 12  # more digits than this in a declared size is refused before int() sees it
_PNM_TOKEN = re.compile(rb"(?:\s|#[^\n\r]*)*(\d+)")
_PAM_LINE = re.compile(rb"^[ \t]*(WIDTH|HEIGHT|DEPTH|MAXVAL)[ \t]+(\d+)", re.M)
_JPEG_SOF = frozenset(range(0xC0, 0xD0)) - {0xC4, 0xC8, 0xCC}
_JPEG_NO_LENGTH = frozenset(range(0xD0, 0xDA)) | {0x01}

#: ``read(offset, count)``: up to ``count`` bytes of the file at ``offset``. Header parsers read
#: through it, so that a size stored far into a file costs a seek, not reading what precedes it.
Read = Callable[[int, int], bytes]


@dataclass(frozen=True)
class ImageHeader:
    """What a header says before any pixel is decoded."""

    width: int
    height: int
    maxval: int | None = None  # PNM/PAM: the largest sample value (nav2 scales by it)
    data_bytes: int | None = None  # binary PNM/PAM: header plus pixels; the rest is ignored


def _number(token: bytes) -> int:
    if len(token) > _SIZE_DIGITS:
        raise CdtError(f"the header declares a size of {len(token)} digits")
    return int(token)


def _pnm_header(read: Read) -> ImageHeader | None:
    """P1-P6: width, height (and maxval but for bitmaps) after the magic, comments allowed."""
    head = read(0, _PNM_HEADER_MAX)
    kind = head[1:2]
    tokens, pos = [], 2
    for _ in range(2 if kind in b"14" else 3):
        m = _PNM_TOKEN.match(head, pos)
        if m is None or m.end() == len(head):
            return None
        tokens.append(_number(m[1]))
        pos = m.end()
    w, h = tokens[0], tokens[1]
    maxval = tokens[2] if len(tokens) == 3 else 1
    if not 1 <= maxval <= 65535:
        raise CdtError(f"PNM maxval {maxval} is outside [1, 65535]")
    if kind not in b"456":
        return ImageHeader(w, h, maxval)
    sample = 1 if maxval < 256 else 2
    pixels = (w + 7) // 8 * h if kind == b"4" else w * h * sample * (3 if kind == b"6" else 1)
    return ImageHeader(w, h, maxval, pos + 1 + pixels)  # one whitespace byte ends the header


def _pam_header(read: Read) -> ImageHeader | None:
    head = read(0, _PNM_HEADER_MAX)
    end = head.find(b"ENDHDR")
    if end < 0:
        return None
    fields = {k: _number(v) for k, v in _PAM_LINE.findall(head[:end])}
    if "WIDTH" not in fields or "HEIGHT" not in fields:
        return None
    w, h, maxval = fields["WIDTH"], fields["HEIGHT"], fields.get("MAXVAL", 255)
    if not 1 <= maxval <= 65535:
        raise CdtError(f"PAM maxval {maxval} is outside [1, 65535]")
    pixels = w * h * fields.get("DEPTH", 1) * (1 if maxval < 256 else 2)
    return ImageHeader(w, h, maxval, end + len(b"ENDHDR\n") + pixels)


def _tiff_size(read: Read) -> tuple[int, int] | None:
    """ImageWidth (256) and ImageLength (257) of the first directory, wherever it is (classic
    TIFF and BigTIFF)."""
    head = read(0, 16)
    end = "<" if head[:2] == b"II" else ">"
    (magic,) = struct.unpack_from(end + "H", head, 2)
    if magic == 43:  # BigTIFF: 8-byte offsets and counts, 20-byte entries
        (ifd,) = struct.unpack_from(end + "Q", head, 8)
        (n,) = struct.unpack(end + "Q", read(ifd, 8))
        count_fmt, entry, value_at = "Q", 20, 12
    else:
        (ifd,) = struct.unpack_from(end + "I", head, 4)
        (n,) = struct.unpack(end + "H", read(ifd, 2))
        count_fmt, entry, value_at = "H", 12, 8
    first = ifd + struct.calcsize(count_fmt)
    table = read(first, entry * min(n, 4096))
    size: dict[int, int] = {}
    for k in range(len(table) // entry):
        tag, typ = struct.unpack_from(end + "HH", table, entry * k)
        if tag in (256, 257):
            fmt = {3: "H", 4: "I", 16: "Q"}.get(typ)
            if fmt is None:
                return None
            (size[tag],) = struct.unpack_from(end + fmt, table, entry * k + value_at)
    return (size[256], size[257]) if len(size) == 2 else None


def _jpeg_size(read: Read) -> tuple[int, int] | None:
    """Walk the marker segments (skipping fill bytes) to the first start-of-frame."""
    i = 2
    for _ in range(_JPEG_MAX_SEGMENTS):
        marker = read(i, 2)
        if len(marker) < 2 or marker[0] != 0xFF:
            return None
        if marker[1] == 0xFF:  # fill bytes: skip the whole run at once
            run = read(i + 1, _FILL_CHUNK)
            stripped = run.lstrip(b"\xff")
            if not stripped:
                i += 1 + len(run)
                if not run:
                    return None
                continue
            i += len(run) - len(stripped)
            continue
        if marker[1] in _JPEG_SOF:
            frame = read(i + 5, 4)
            if len(frame) < 4:
                return None
            h, w = struct.unpack(">HH", frame)
            return w, h
        if marker[1] in _JPEG_NO_LENGTH:
            i += 2
            continue
        length = read(i + 2, 2)
        if len(length) < 2:
            return None
        i += 2 + struct.unpack(">H", length)[0]
    return None


def image_header(read: Read) -> ImageHeader | None:
    """Size (and PNM maxval) from the header of a PNG, BMP, PNM/PAM, TIFF or JPEG file.

    None when the format is another: the caller then checks the decoded image. Reading the
    size first is what lets a small compressed file that would decode to gigabytes be refused
    before any pixel is allocated. A header that is cut short or inconsistent raises CdtError.
    """
    head = read(0, 32)
    try:
        size: tuple[int, int] | None
        if head.startswith(b"\x89PNG\r\n\x1a\n"):
            size = struct.unpack_from(">II", head, 16) if head[12:16] == b"IHDR" else None
        elif head.startswith(b"BM"):
            (dib,) = struct.unpack_from("<I", head, 14)
            if dib == 12:
                size = struct.unpack_from("<HH", head, 18)
            else:
                w, h = struct.unpack_from("<ii", head, 18)
                size = abs(w), abs(h)
        elif head[:1] == b"P" and head[1:2] in b"123456" and len(head) > 2:
            return _pnm_header(read)
        elif head.startswith(b"P7"):
            return _pam_header(read)
        elif head.startswith((b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")):
            size = _tiff_size(read)
        elif head.startswith(b"\xff\xd8\xff"):
            size = _jpeg_size(read)
        else:
            return None
    except struct.error:
        size = None
    if size is None:
        raise CdtError("no image size found in its header (truncated or corrupt image)")
    return ImageHeader(int(size[0]), int(size[1]))


def image_size(head: bytes) -> tuple[int, int] | None:
    """(width, height) of an image whose bytes are ``head`` (None for other formats)."""
    header = image_header(_bytes_reader(head))
    return None if header is None else (header.width, header.height)


def _bytes_reader(data: bytes | memoryview) -> Read:
    return lambda offset, count: bytes(data[offset : offset + count])


def file_reader(fd: int) -> Read:
    """Reads of an open file by offset (pread: no shared file position to disturb)."""
    return lambda offset, count: os.pread(fd, count, offset)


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


def _silence_opencv_log() -> None:
    """OpenCV's own log lines ("[ERROR:0@0.1] global loadsave.cpp ...") are not for the user:
    a file it cannot decode is one cdt message. (libpng and libtiff warnings are still
    captured.) The call lives where the installed OpenCV has it: ``cv2.utils.logging`` in
    most 4.x and 5.x wheels, ``cv2.setLogLevel`` in some builds without that submodule."""
    logging = getattr(getattr(cv2, "utils", None), "logging", None)
    if logging is not None and hasattr(logging, "setLogLevel"):
        logging.setLogLevel(logging.LOG_LEVEL_SILENT)
    elif hasattr(cv2, "setLogLevel"):
        cv2.setLogLevel(0)  # LOG_LEVEL_SILENT


_silence_opencv_log()


def decode_image(data: bytes, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Pixels as stored (no colour conversion, no 16 -> 8 bit reduction), but PNM samples
    scaled to their full range by the header's maxval, as nav2 reads them.

    The size is checked from the header before decoding when the format says it up front.
    """
    header = image_header(_bytes_reader(data))
    if header is not None:
        check_pixels(header.width, header.height, max_pixels)
    with _captured_stderr() as noise:
        try:
            image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
        except cv2.error:
            image = None
    if image is None:
        if header is not None:  # the header read: the pixel data is short or damaged
            noise = ["truncated or corrupt pixel data"]
        why = f" ({' '.join(noise)[:120]})" if noise else ""
        raise CdtError(f"not a readable image (PNG, PGM, BMP, TIFF or JPEG expected){why}")
    check_pixels(image.shape[1], image.shape[0], max_pixels)
    if image.dtype not in (np.uint8, np.uint16):
        raise CdtError(f"unsupported pixel type {image.dtype} (8 or 16 bit expected)")
    if header is not None and header.maxval is not None:
        image = full_range(image, header.maxval)
    return image


def full_range(image: np.ndarray, maxval: int) -> np.ndarray:
    """Samples of a PNM with ``maxval`` (as decoded: 0..maxval) scaled to 16 bits.

    nav2's map_server reads images through GraphicsMagick, which scales a PNM sample v to
    round(v * 65535 / maxval) (its 16-bit quantum) before the occupancy thresholds see it;
    this does the same, so a PGM with maxval 100, 1000 or 4095 reads as nav2 reads it.
    maxval 255 and 65535 (and bitmaps, decoded as 0/255) are already full range.
    """
    full = _MAX_OF_DTYPE[image.dtype]
    if maxval == full or (maxval == 1 and image.dtype == np.uint8):
        return image
    levels = np.arange(maxval + 1, dtype=np.uint64)
    table = ((levels * 131070 + maxval) // (2 * maxval)).astype(np.uint16)
    return table[np.minimum(image, maxval)]


_MAX_OF_DTYPE = {np.dtype(np.uint8): 255, np.dtype(np.uint16): 65535}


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
