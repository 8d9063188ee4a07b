"""The small map most command-line tests share: 60 x 40 pixels, a room with a box obstacle
(x 15..22, y 10..25) and, behind a wall at x 40..42, a second room (another component)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np


def rooms_image(box: tuple[slice, slice] = (slice(10, 25), slice(15, 22))) -> np.ndarray:
    """The map as an 8-bit image (255 free, 0 occupied); ``box``: the obstacle's rows, columns."""
    img = np.full((40, 60), 255, np.uint8)
    img[:, 40:42] = 0
    img[box] = 0
    return img


def write_rooms(directory: Path) -> Path:
    """``directory``/rooms.png, the map; returns the directory."""
    cv2.imwrite(str(directory / "rooms.png"), rooms_image())
    return directory
