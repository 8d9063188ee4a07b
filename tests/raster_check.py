"""Exact test of a polyline against an occupancy raster (pixel frame), independent of cdt_cli.

Pixel (r, c) is the closed square [c, c+1] x [r, r+1]; everything outside the image is
blocked. A path is fine where it runs in free pixels or along their edges; it *crosses* the
raster if any segment enters the open interior of a blocked pixel, runs along an edge between
two blocked pixels, leaves the image, or passes through a lattice point where two blocked
pixels touch diagonally between two free ones (also by bending there from one free pixel to
the other).

Arithmetic is exact: float coordinates are dyadic rationals, so scaling them all by a common
power of two gives Python integers, and every comparison below is an integer comparison.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _to_ints(values: Sequence[float]) -> tuple[list[int], int]:
    """Exact integers ``n_i`` and a power of two ``d`` with ``values[i] == n_i / d``."""
    ratios = [float(v).as_integer_ratio() for v in values]
    d = max(den for _, den in ratios)
    return [num * (d // den) for num, den in ratios], d


def _ceil_div(a: int, b: int) -> int:
    return -((-a) // b)


class _Grid:
    """Blocked pixels padded by one blocked ring, so lookups just outside the image work."""

    def __init__(self, occupied: np.ndarray):
        self.b = np.pad(np.asarray(occupied, bool), 1, constant_values=True)

    def transposed(self) -> _Grid:
        g = _Grid.__new__(_Grid)
        g.b = self.b.T
        return g

    def blocked(self, r: int, c: int) -> bool:
        return bool(self.b[r + 1, c + 1])

    def any_blocked(self, r0: int, r1: int, c: int) -> bool:
        """Any blocked pixel in rows r0..r1 (inclusive) of column c."""
        return r1 >= r0 and bool(self.b[r0 + 1 : r1 + 2, c + 1].any())

    def pinch(self, k: int, m: int) -> bool:
        """Lattice point (x=k, y=m) where blocked pixels touch only diagonally."""
        ul, ur = self.blocked(m - 1, k - 1), self.blocked(m - 1, k)
        ll, lr = self.blocked(m, k - 1), self.blocked(m, k)
        return (ul and lr and not ur and not ll) or (ur and ll and not ul and not lr)


def _vertical_crosses(g: _Grid, x: int, y0: int, y1: int, d: int) -> bool:
    """Segment x = const from y0 to y1 (scaled by d)."""
    lo, hi = min(y0, y1), max(y0, y1)
    r0, r1 = lo // d, _ceil_div(hi, d) - 1
    if x % d:
        return g.any_blocked(r0, r1, x // d)
    k = x // d
    if any(g.blocked(r, k - 1) and g.blocked(r, k) for r in range(r0, r1 + 1)):
        return True
    return any(g.pinch(k, m) for m in range(lo // d + 1, _ceil_div(hi, d)))


def _segment_crosses(g: _Grid, x0: int, y0: int, x1: int, y1: int, d: int) -> bool:
    """One segment (coordinates scaled by d), walked column strip by column strip."""
    if abs(x1 - x0) > abs(y1 - y0):  # walk the axis with fewer strips
        return _segment_crosses(g.transposed(), y0, x0, y1, x1, d)
    if x0 == x1:
        return y0 != y1 and _vertical_crosses(g, x0, y0, y1, d)
    if x1 < x0:
        x0, y0, x1, y1 = x1, y1, x0, y0
    den = x1 - x0  # y(x) = (y0 * den + (x - x0) * (y1 - y0)) / den, exactly
    unit = d * den

    def y_num(x: int) -> int:
        return y0 * den + (x - x0) * (y1 - y0)

    for c in range(x0 // d, _ceil_div(x1, d)):
        xa, xb = max(c * d, x0), min((c + 1) * d, x1)
        lo, hi = sorted((y_num(xa), y_num(xb)))
        if g.any_blocked(lo // unit, _ceil_div(hi, unit) - 1, c):
            return True
        k = c + 1
        if k * d < x1:
            num = y_num(k * d)
            if num % unit == 0 and g.pinch(k, num // unit):
                return True
    return False


def _point_blocked(g: _Grid, x: int, y: int, d: int) -> bool:
    """A point is in free space iff some pixel whose closed square holds it is free."""
    cols = {x // d, (x - 1) // d} if x % d == 0 else {x // d}
    rows = {y // d, (y - 1) // d} if y % d == 0 else {y // d}
    return all(g.blocked(r, c) for r in rows for c in cols)


def _free_quadrants(g: _Grid, k: int, m: int, dx: int, dy: int) -> set[tuple[int, int]]:
    """Free pixels at lattice point (k, m) whose closed square holds the ray's start."""
    cols = {k - 1, k} if dx == 0 else ({k} if dx > 0 else {k - 1})
    rows = {m - 1, m} if dy == 0 else ({m} if dy > 0 else {m - 1})
    return {(r, c) for r in rows for c in cols if not g.blocked(r, c)}


def path_crosses_blocked(occupied: np.ndarray, path_px: Sequence[Sequence[float]]) -> bool:
    """Whether the polyline (pixel frame) crosses a blocked pixel of ``occupied`` (True =
    blocked), leaves the image, or passes through a diagonal pinch corner."""
    occ = np.asarray(occupied, bool)
    h, w = occ.shape
    pts = [(float(p[0]), float(p[1])) for p in path_px]
    if not pts:
        return False
    flat, d = _to_ints([v for p in pts for v in p])
    xy = [(flat[2 * i], flat[2 * i + 1]) for i in range(len(pts))]
    xy = [p for i, p in enumerate(xy) if i == 0 or p != xy[i - 1]]
    g = _Grid(occ)
    for x, y in xy:
        if not (0 <= x <= w * d and 0 <= y <= h * d) or _point_blocked(g, x, y, d):
            return True
    for (xa, ya), (xb, yb) in zip(xy, xy[1:], strict=False):
        if _segment_crosses(g, xa, ya, xb, yb, d):
            return True
    for (xp, yp), (x, y), (xn, yn) in zip(xy, xy[1:], xy[2:], strict=False):
        if x % d or y % d or not g.pinch(x // d, y // d):
            continue
        k, m = x // d, y // d
        if not _free_quadrants(g, k, m, xp - x, yp - y) & _free_quadrants(g, k, m, xn - x, yn - y):
            return True
    return False
