"""MovingAI grids with Polyanya's Euclidean optimal lengths, as test cases.

Frame convention: a grid cell at column x, row y is the unit square [x, x+1] x [y, y+1] of
the pixel frame (x right, y down, origin at the top-left corner), exactly like an image pixel.
A scenario's start (sx, sy) and goal (gx, gy) are taken literally as the points (sx, sy) and
(gx, gy) of that frame, i.e. the top-left *corner* of the named cell, not its centre. That is
the convention under which Polyanya's lengths are optimal, with two blocked cells that touch
only at a corner blocking passage through that corner.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

FREE_CHARS = frozenset(".GS")
Case = tuple[tuple[float, float], tuple[float, float], float]


def read_map(map_path: Path) -> np.ndarray:
    """Occupancy grid of a MovingAI ``.map`` (True = blocked); LF or CRLF line ends."""
    lines = Path(map_path).read_text().splitlines()
    header = {}
    for i, line in enumerate(lines):
        if line.strip() == "map":
            rows = lines[i + 1 :]
            break
        key, _, value = line.partition(" ")
        header[key] = value.strip()
    else:
        raise ValueError(f"{map_path}: no 'map' line")
    h, w = int(header["height"]), int(header["width"])
    rows = [r for r in rows if r][:h]
    if len(rows) != h or any(len(r) != w for r in rows):
        raise ValueError(f"{map_path}: grid is not {w}x{h}")
    chars = np.array([list(r) for r in rows])
    return ~np.isin(chars, list(FREE_CHARS))


def load_cases(map_path: Path) -> tuple[np.ndarray, list[Case]]:
    """(blocked mask, [(start_xy, goal_xy, length)]) for a map in movingai-polyanya/.

    ``length`` is Polyanya's Euclidean optimum, ``inf`` where it reports -1 (unreachable).
    Rows of ``<map>.map.scen`` and ``<map>.polyanya.csv`` pair up in order.
    """
    map_path = Path(map_path)
    occupied = read_map(map_path)
    scen = map_path.with_name(map_path.name + ".scen").read_text().splitlines()
    queries = [
        line.split("\t") if "\t" in line else line.split() for line in scen[1:] if line.strip()
    ]
    stem = map_path.name.removesuffix(".map")
    with open(map_path.with_name(stem + ".polyanya.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if len(rows) != len(queries):
        raise ValueError(f"{map_path}: {len(queries)} scenario lines, {len(rows)} results")
    cases = []
    for q, row in zip(queries, rows, strict=True):
        sx, sy, gx, gy = (float(v) for v in q[4:8])
        dist = float(row["Distance"])
        cases.append(((sx, sy), (gx, gy), np.inf if dist < 0 else dist))
    return occupied, cases
