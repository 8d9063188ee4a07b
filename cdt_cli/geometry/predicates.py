"""Exact geometric predicates on floating-point input.

``orient`` is Shewchuk's orientation test: the sign of the determinant
(a - p) x (b - p), positive when a, b, p turn counter-clockwise (p left of a -> b). It is
evaluated in floating point with Shewchuk's forward error bound, and only when the float value
is too close to zero to trust is it recomputed exactly, in integers, on the floats. So the sign
is always that of the exact determinant of the given floats, at nearly the cost of floats:
a point a hair off a wall or a pinch is never rounded onto it.
"""

from __future__ import annotations

# Shewchuk's ccwerrboundA = (3 + 16 eps) eps with eps = 2^-53.
ERRBOUND = (3.0 + 16.0 * 2.0**-53) * 2.0**-53
_LATTICE_PRODUCT = 2.0**52


def orient_exact(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> int:
    """Sign of (a - p) x (b - p), computed exactly: every float is an integer over a power of
    two, so on a common denominator the determinant is an integer (the filter's fallback)."""
    ratios = [v.as_integer_ratio() for v in (ax, ay, bx, by, px, py)]
    shift = max(d.bit_length() for _, d in ratios) - 1
    iax, iay, ibx, iby, ipx, ipy = (n << (shift - d.bit_length() + 1) for n, d in ratios)
    det = (iax - ipx) * (iby - ipy) - (iay - ipy) * (ibx - ipx)
    return (det > 0) - (det < 0)


def orient_sign(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> int:
    """Sign of (a - p) x (b - p) for one point: +1 left of a -> b, -1 right, 0 on the line."""
    left = (ax - px) * (by - py)
    right = (ay - py) * (bx - px)
    det = left - right
    bound = ERRBOUND * (abs(left) + abs(right))
    if det > bound:
        return 1
    if det < -bound:
        return -1
    if (ax == px or by == py) and (ay == py or bx == px):
        return 0  # both products have an exact zero factor (a point on an axis-aligned edge)
    if (
        abs(left) + abs(right) < _LATTICE_PRODUCT
        and ax == int(ax) and ay == int(ay) and bx == int(bx) and by == int(by)
        and px == int(px) and py == int(py)
    ):  # fmt: skip
        # integers (a pixel map's lattice) whose products stay below 2^52: every operation
        # above was exact
        return (det > 0) - (det < 0)
    return orient_exact(ax, ay, bx, by, px, py)


def orient_signs(ax, ay, bx, by, px, py):
    """``orient_sign`` over numpy arrays (int8): the float filter vectorised, ``orient_sign``
    itself where it cannot decide."""
    import numpy as np

    left = (ax - px) * (by - py)
    right = (ay - py) * (bx - px)
    det = left - right
    bound = ERRBOUND * (np.abs(left) + np.abs(right))
    out = np.where(det > bound, 1, np.where(det < -bound, -1, 0)).astype(np.int8)
    unsure = np.flatnonzero(np.abs(det) <= bound)
    if len(unsure):
        cols = [
            np.broadcast_to(np.asarray(v, np.float64), det.shape).ravel()[unsure].tolist()
            for v in (ax, ay, bx, by, px, py)
        ]
        out.ravel()[unsure] = [orient_sign(*v) for v in zip(*cols, strict=True)]
    return out
