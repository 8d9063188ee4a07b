"""Exact geometric predicates on floating-point input.

``orient`` is Shewchuk's orientation test: the sign of the determinant
(a - p) x (b - p), positive when a, b, p turn counter-clockwise (p left of a -> b). It is
evaluated in floating point with Shewchuk's forward error bound, and only when the float value
is too close to zero to trust is it recomputed exactly on the floats as rationals. So the sign
is always that of the exact determinant of the given floats, at nearly the cost of floats:
a point a hair off a wall or a pinch is never rounded onto it.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

# Shewchuk's ccwerrboundA = (3 + 16 eps) eps with eps = 2^-53.
_ERRBOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53


def orient_exact(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> int:
    """Sign of (a - p) x (b - p), computed in rationals (slow; the filter's fallback)."""
    fax, fay, fbx, fby, fpx, fpy = (Fraction(v) for v in (ax, ay, bx, by, px, py))
    det = (fax - fpx) * (fby - fpy) - (fay - fpy) * (fbx - fpx)
    return (det > 0) - (det < 0)


def orient_sign(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> int:
    """Sign of (a - p) x (b - p) for one point: +1 left of a -> b, -1 right, 0 on the line."""
    left = (ax - px) * (by - py)
    right = (ay - py) * (bx - px)
    det = left - right
    bound = _ERRBOUND * (abs(left) + abs(right))
    if det > bound:
        return 1
    if det < -bound:
        return -1
    if (ax == px or by == py) and (ay == py or bx == px):
        return 0  # both products have an exact zero factor (a point on an axis-aligned edge)
    return orient_exact(ax, ay, bx, by, px, py)


def orient_signs(ax, ay, bx, by, px, py) -> np.ndarray:
    """``orient_sign`` over arrays (int8): the float filter vectorised, rationals where unsure."""
    left = (ax - px) * (by - py)
    right = (ay - py) * (bx - px)
    det = left - right
    bound = _ERRBOUND * (np.abs(left) + np.abs(right))
    out = np.where(det > bound, 1, np.where(det < -bound, -1, 0)).astype(np.int8)
    zero = ((ax == px) | (by == py)) & ((ay == py) | (bx == px))
    unsure = np.flatnonzero((np.abs(det) <= bound) & ~zero)
    if len(unsure):
        cols = [np.broadcast_to(np.asarray(v, np.float64), det.shape)[unsure].tolist()
                for v in (ax, ay, bx, by, px, py)]
        out[unsure] = [orient_exact(*row) for row in zip(*cols, strict=True)]
    return out
