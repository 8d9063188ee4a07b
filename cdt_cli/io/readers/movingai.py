"""MovingAI benchmark grids (.map): '.', 'G', 'S' free, every other symbol blocked; pixel frame."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.occupancy import UNKNOWN
from cdt_cli.io.readers.image import check_pixels, pixel_frame
from cdt_cli.io.readers.source import DEFAULT_MAX_PIXELS, Source

_BLOCKED = np.ones(256, dtype=bool)
_BLOCKED[list(b".GS")] = False


def parse_movingai(data: bytes, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """(H, W) bool blocked grid; row 0 of the file is row 0 (top) of the grid.

    The declared size is checked against ``max_pixels`` before the grid is built.
    """
    lines = data.splitlines()  # handles LF, CRLF and CR
    header: dict[str, bytes] = {}
    for i, line in enumerate(lines):
        words = line.split()
        if not words:
            continue
        if words[0].lower() == b"map" and len(words) == 1:
            body = lines[i + 1 :]
            break
        if len(words) != 2:
            raise CdtError(f"line {i + 1}: expected 'key value' in the header, got {line[:40]!r}")
        header[words[0].lower().decode("ascii", "replace")] = words[1]
    else:
        raise CdtError("not a MovingAI map: no 'map' line ends the header")
    for key in ("type", "height", "width"):
        if key not in header:
            raise CdtError(f"not a MovingAI map: header has no '{key}'")
    try:
        h, w = int(header["height"]), int(header["width"])
    except ValueError:
        raise CdtError("height and width must be whole numbers") from None
    if h <= 0 or w <= 0:
        raise CdtError(f"grid size {w}x{h} must be positive")
    check_pixels(w, h, max_pixels)
    rows = body[:h]
    if len(rows) < h or any(line.strip() for line in body[h:]):
        found = sum(1 for line in body if line.strip())
        raise CdtError(f"expected {h} grid rows after 'map', found {found}")
    for r, row in enumerate(rows):
        if len(row) != w:
            raise CdtError(f"grid row {r} has {len(row)} cells, expected {w}")
    grid = np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(h, w)
    return _BLOCKED[grid]


def read_movingai(
    path: Path,
    data: bytes,
    *,
    unknown: str,
    frame: str | None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> Source:
    if unknown not in UNKNOWN:
        raise CdtError(f"unknown {unknown!r} is not one of {', '.join(UNKNOWN)}")
    fr = pixel_frame(frame, "a MovingAI map")
    blocked = parse_movingai(data, max_pixels)
    if blocked.all():
        raise CdtError("no free space (every cell is blocked)")
    return Source(
        occupied=blocked,
        free_space=None,
        frame=fr,
        sha256=hashlib.sha256(data).hexdigest(),
        params={"frame": fr.name},
        path=str(path),
        kind="movingai",
    )
