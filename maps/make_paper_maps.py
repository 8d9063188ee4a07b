"""Rebuild the CDT-Dijkstra paper's four test environments as occupancy images.

Deterministic (fixed seeds, integer geometry): running it again writes identical PNGs and
tasks.json. Black (0) is obstacle, white (255) is free; pixel frame (x right, y down).

    python maps/make_paper_maps.py [output_dir]
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import cv2
import numpy as np

FREE, OBST = 255, 0
CLEARANCE = 8  # task points keep this many pixels from any obstacle


def _poly(img: np.ndarray, pts: np.ndarray) -> None:
    cv2.fillPoly(img, [np.round(pts).astype(np.int32)], OBST)


def _shape(kind: str, size: float) -> np.ndarray:
    """Outline of a named obstacle shape, centred at the origin, about ``size`` across."""
    s = size / 2
    if kind == "triangle":
        return np.array([[-s, s], [s, s * 0.6], [-s * 0.2, -s]])
    if kind == "hexagon":
        a = np.arange(6) * math.pi / 3
        return np.c_[s * np.cos(a), s * 0.7 * np.sin(a)]
    if kind == "rhombus":
        return np.array([[-s, 0], [0, -s * 0.5], [s, 0], [0, s * 0.5]]) + [[0, 0]]
    if kind == "rectangle":
        return np.array([[-s, -s * 0.4], [s, -s * 0.4], [s, s * 0.4], [-s, s * 0.4]])
    if kind == "L":
        t = s * 0.45
        return np.array([[-s, -s], [-s + t, -s], [-s + t, s - t], [s, s - t], [s, s], [-s, s]])
    if kind == "cross":
        t = s * 0.35
        return np.array(
            [[-t, -s], [t, -s], [t, -t], [s, -t], [s, t], [t, t], [t, s], [-t, s], [-t, t],
             [-s, t], [-s, -t], [-t, -t]]
        )  # fmt: skip
    if kind == "arrow":
        t = s * 0.2
        return np.array(
            [[-s, -t], [s * 0.3, -t], [s * 0.3, -s * 0.6], [s, 0], [s * 0.3, s * 0.6],
             [s * 0.3, t], [-s, t]]
        )  # fmt: skip
    if kind == "U":
        t = s * 0.35
        return np.array(
            [[-s, -s], [-s + t, -s], [-s + t, s - t], [s - t, s - t], [s - t, -s], [s, -s],
             [s, s], [-s, s]]
        )  # fmt: skip
    if kind == "star":
        a = np.arange(10) * math.pi / 5
        r = np.where(np.arange(10) % 2 == 0, s, s * 0.45)
        return np.c_[r * np.cos(a), r * np.sin(a)]
    if kind == "T":
        t = s * 0.3
        return np.array([[-s, -s], [s, -s], [s, -s + t], [t / 2, -s + t], [t / 2, s],
                         [-t / 2, s], [-t / 2, -s + t], [-s, -s + t]])  # fmt: skip
    raise ValueError(kind)


def _place(img: np.ndarray, kind: str, cx: float, cy: float, size: float, angle: float) -> None:
    c, s = math.cos(angle), math.sin(angle)
    pts = _shape(kind, size) @ np.array([[c, s], [-s, c]]) + [cx, cy]
    _poly(img, pts)


def cluttered() -> np.ndarray:
    """14 independent obstacles of varied shapes, spread over a jittered 4 x 4 grid."""
    rng = np.random.default_rng(14)
    img = np.full((1000, 1000), FREE, np.uint8)
    kinds = ["circle", "triangle", "hexagon", "L", "rhombus", "cross", "circle", "arrow",
             "U", "rectangle", "star", "T", "circle", "hexagon"]  # fmt: skip
    slots = [(i, j) for j in range(4) for i in range(4) if (i, j) not in ((1, 1), (2, 2))]
    for kind, (i, j) in zip(kinds, slots, strict=True):
        cx = 125 + 250 * i + rng.integers(-25, 26)
        cy = 125 + 250 * j + rng.integers(-25, 26)
        size = int(rng.integers(110, 160))
        if kind == "circle":
            cv2.circle(img, (int(cx), int(cy)), size // 2, OBST, -1)
        else:
            _place(img, kind, cx, cy, size, float(rng.uniform(0, math.pi)))
    return img


def trap() -> np.ndarray:
    """An octagonal wall and an inner ring, each with one narrow gap on opposite sides."""
    img = np.full((1000, 1000), FREE, np.uint8)
    a = (np.arange(8) + 0.5) * math.pi / 4
    octagon = np.c_[500 + 400 * np.cos(a), 500 + 400 * np.sin(a)]
    cv2.polylines(img, [np.round(octagon).astype(np.int32)], True, OBST, 14)
    img[110:150, 485:515] = FREE  # the gap at the top of the octagon, 30 px wide
    cv2.circle(img, (500, 500), 170, OBST, 14)
    img[655:690, 488:512] = FREE  # the ring's gap at the bottom, 24 px wide
    return img


def maze() -> np.ndarray:
    """A 10 x 10 perfect maze (walls joined to the border) plus one free-standing pillar."""
    rng = np.random.default_rng(7)
    n, cell, wall = 10, 100, 12
    img = np.full((1000, 1000), FREE, np.uint8)
    right = np.ones((n, n), bool)  # wall to the right of cell (r, c)
    down = np.ones((n, n), bool)  # wall below cell (r, c)
    seen = np.zeros((n, n), bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        r, c = stack[-1]
        nbrs = [(r + dr, c + dc) for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0))
                if 0 <= r + dr < n and 0 <= c + dc < n and not seen[r + dr, c + dc]]  # fmt: skip
        if not nbrs:
            stack.pop()
            continue
        r2, c2 = nbrs[rng.integers(len(nbrs))]
        if r2 == r:
            right[r, min(c, c2)] = False
        else:
            down[min(r, r2), c] = False
        seen[r2, c2] = True
        stack.append((r2, c2))
    h = wall // 2
    img[:h, :] = img[-h:, :] = img[:, :h] = img[:, -h:] = OBST
    for r in range(n):
        for c in range(n):
            x, y = (c + 1) * cell, (r + 1) * cell
            if right[r, c] and c < n - 1:
                img[r * cell : y + h, x - h : x + h] = OBST
            if down[r, c] and r < n - 1:
                img[y - h : y + h, c * cell : x + h] = OBST
    img[435:465, 435:465] = OBST  # the independent pillar, in cell (4, 4)
    return img


MUSEUM = 9706


def museum() -> np.ndarray:
    """A museum floor: a long hall between two wings of galleries, doors into every gallery,
    14 pillars in the hall and 24 display cases in the galleries (38 independent obstacles)."""
    n, t = MUSEUM, 60
    img = np.full((n, n), FREE, np.uint8)
    img[:t, :] = img[-t:, :] = img[:, :t] = img[:, -t:] = OBST
    hall_top, hall_bottom, door = 4000, 5700, 260
    top_walls = [1900, 3800, 5800, 7700]
    bottom_walls = [2400, 4850, 7300]
    for x in top_walls:
        img[:hall_top, x - 20 : x + 20] = OBST
    for x in bottom_walls:
        img[hall_bottom:, x - 20 : x + 20] = OBST
    for y, walls in ((hall_top, top_walls), (hall_bottom, bottom_walls)):
        img[y - 20 : y + 20, :] = OBST
        edges = [0, *walls, n]
        for x0, x1 in zip(edges, edges[1:], strict=False):
            mid = (x0 + x1) // 2
            img[y - 20 : y + 20, mid - door // 2 : mid + door // 2] = FREE
    for row_y in (4450, 5250):  # pillars of the hall
        for k in range(7):
            cv2.circle(img, (900 + k * 1300, row_y), 70, OBST, -1)
    rng = np.random.default_rng(38)
    galleries = [
        (x0, t, x1, hall_top, 3) for x0, x1 in zip([0, *top_walls], [*top_walls, n], strict=True)
    ]
    galleries += [
        (x0, hall_bottom, x1, n - t, 3 if k == 0 else 2)
        for k, (x0, x1) in enumerate(zip([0, *bottom_walls], [*bottom_walls, n], strict=True))
    ]
    for x0, y0, x1, y1, count in galleries:
        for k in range(count):
            cx = x0 + (x1 - x0) * (k + 1) / (count + 1) + rng.integers(-80, 81)
            cy = (y0 + y1) / 2 + rng.integers(-600, 601)
            w, h = int(rng.integers(250, 520)), int(rng.integers(120, 260))
            ang = float(rng.choice([0.0, math.pi / 2, rng.uniform(0, math.pi)]))
            c, s = math.cos(ang), math.sin(ang)
            box = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
            _poly(img, box @ np.array([[c, s], [-s, c]]) + [cx, cy])
    return img


TASKS = {
    "cluttered": {"start": [500, 500], "goals": [[40, 40], [960, 40], [40, 960], [960, 960]]},
    "trap": {"start": [500, 500], "goals": [[60, 60], [940, 60], [60, 940], [940, 940]]},
    "maze": {"start": [50, 50], "goals": [[950, 950], [950, 50], [50, 950], [550, 550]]},
    "museum": {
        "start": [300, 4850],
        "goals": [[9400, 300], [9400, 9400], [300, 9400], [4850, 300]],
    },
}


def independent_obstacles(img: np.ndarray) -> int:
    """Obstacle components (8-connected) that do not touch the image border."""
    n, labels = cv2.connectedComponents((img == OBST).astype(np.uint8), connectivity=8)
    edge = np.unique(np.r_[labels[0], labels[-1], labels[:, 0], labels[:, -1]])
    return n - 1 - int(np.count_nonzero(edge))


def _check_point(img: np.ndarray, name: str, p: list[int]) -> None:
    x, y = p
    r = CLEARANCE
    patch = img[max(y - r, 0) : y + r, max(x - r, 0) : x + r]
    if x - r < 0 or y - r < 0 or (patch != FREE).any():
        raise SystemExit(f"{name}: task point {p} is not clear of obstacles")


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tasks = {}
    for name, make in (("cluttered", cluttered), ("trap", trap), ("maze", maze),
                       ("museum", museum)):  # fmt: skip
        img = make()
        for p in [TASKS[name]["start"], *TASKS[name]["goals"]]:
            _check_point(img, name, p)
        params = [cv2.IMWRITE_PNG_COMPRESSION, 9]
        if name == "museum":
            params += [cv2.IMWRITE_PNG_BILEVEL, 1]
        cv2.imwrite(str(out / f"{name}.png"), img, params)
        tasks[name] = {
            "image": f"{name}.png",
            "size": [img.shape[1], img.shape[0]],
            "independent_obstacles": independent_obstacles(img),
            "frame": "pixel",
            **TASKS[name],
        }
        print(name, tasks[name]["size"], tasks[name]["independent_obstacles"], "obstacles")
    (out / "tasks.json").write_text(json.dumps(tasks, indent=2) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent)
