"""Time free_space_from_mask (median of 5) and count vertices on synthetic and real maps.

Usage: python bench/bench_polygons.py [--big]   (--big adds a ~9700 x 9700 building-like map)
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import shapely

from cdt_cli.geometry.polygons import free_space_from_mask

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "maps"


def read_mask(path: Path) -> np.ndarray:
    """Blocked mask of a MovingAI .map (only . G S free) or an image (grey < 128 or 205 blocked)."""
    if path.suffix == ".map":
        lines = path.read_text().splitlines()
        start = next(i for i, line in enumerate(lines) if line.strip() == "map") + 1
        grid = np.array([list(line) for line in lines[start:] if line], dtype="<U1")
        return ~np.isin(grid, [".", "G", "S"])
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    return (grey < 128) | (grey == 205)


def synthetic(size: int, n_obstacles: int, seed: int = 0) -> np.ndarray:
    """Rectangles and discs on an empty square map."""
    rng = np.random.default_rng(seed)
    img = np.zeros((size, size), np.uint8)
    for i in range(n_obstacles):
        x, y = (int(v) for v in rng.integers(0, size, 2))
        r = int(rng.integers(size // 100 + 1, size // 16 + 2))
        if i % 2:
            cv2.circle(img, (x, y), r, 1, -1)
        else:
            cv2.rectangle(img, (x, y), (x + r, y + 2 * r), 1, -1)
    return img.astype(bool)


def building(scale: int = 8) -> np.ndarray | None:
    """A large building map: the museum ROS map upscaled (about 9760 x 8232), with speckle."""
    path = SHARED / "real" / "ros" / "ogm2pgbm" / "museum.pgm"
    if not path.exists():
        return None
    small = read_mask(path).astype(np.uint8)
    big = cv2.resize(small, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    rng = np.random.default_rng(0)
    noise = rng.random(big.shape, dtype=np.float32) < 0.0005
    return (big != 0) ^ noise


def maps(big: bool) -> Iterator[tuple[str, np.ndarray]]:
    yield "synthetic 1000x1000, 20 obstacles", synthetic(1000, 20)
    yield "synthetic 1000x1000, speckle 5%", np.random.default_rng(1).random((1000, 1000)) < 0.05
    if SHARED.exists():
        for path in sorted(SHARED.rglob("*")):
            authors_png = path.suffix == ".png" and "authors" in path.parts
            if path.suffix in (".map", ".pgm") or authors_png:
                yield str(path.relative_to(SHARED)), read_mask(path)
    if big and (mask := building()) is not None:
        yield "museum x8 + speckle", mask


def measure(mask: np.ndarray, simplify: float, repeat: int) -> tuple[float, int, int]:
    """Median seconds, polygon count and vertex count."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        polys = free_space_from_mask(mask, simplify=simplify)
        times.append(time.perf_counter() - t)
    vertices = int(shapely.get_num_coordinates(np.array(polys, dtype=object)).sum()) if polys else 0
    return statistics.median(times), len(polys), vertices


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", action="store_true", help="include a ~9700 x 9700 map")
    args = parser.parse_args()
    free_space_from_mask(np.zeros((4, 4), bool))  # compile once
    print(
        f"{'map':55s} {'size':>11s} {'ms s=0':>8s} {'verts':>8s} {'ms s=1':>8s} {'verts':>8s}"
        f" {'lost px':>8s}"
    )
    for name, mask in maps(args.big):
        repeat = 5 if mask.size < 20_000_000 else 3
        t0, _, v0 = measure(mask, 0.0, repeat)
        t1, _, v1 = measure(mask, 1.0, repeat)
        lost = int(np.count_nonzero(~mask)) - sum(p.area for p in free_space_from_mask(mask))
        size = f"{mask.shape[1]}x{mask.shape[0]}"
        print(
            f"{name[:55]:55s} {size:>11s} {t0 * 1e3:8.1f} {v0:8d} {t1 * 1e3:8.1f} {v1:8d}"
            f" {lost:8.0f}"
        )


if __name__ == "__main__":
    main()
