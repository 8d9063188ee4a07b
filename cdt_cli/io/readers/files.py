"""A map file's bytes, read with no more than its kind can need, and that kind (by extension,
else by content)."""

from __future__ import annotations

import os
import re
from pathlib import Path

from cdt_cli.errors import CdtError
from cdt_cli.io.readers.source import DEFAULT_MAX_PIXELS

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
