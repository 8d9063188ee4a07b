"""Exact geometric predicates on floating-point input.

``orient`` is Shewchuk's orientation test: the sign of the determinant
(a - p) x (b - p), positive when a, b, p turn counter-clockwise (p left of a -> b). It is
evaluated in floating point with Shewchuk's forward error bound, and only when the float value
is too close to zero to trust is it recomputed exactly (expansion arithmetic in C,
``geometry/_predicates.pxd``; in Python integers for inputs hundreds of orders of magnitude
apart). So the sign is always that of the exact determinant of the given floats, at nearly the
cost of floats: a point a hair off a wall or a pinch is never rounded onto it. Python code and
the compiled kernels share that one implementation (``geometry/_orient.pyx``).
"""

from __future__ import annotations

from cdt_cli.geometry._orient import orient_many, orient_one


def orient_exact(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> int:
    """Sign of (a - p) x (b - p), computed exactly: every float is an integer over a power of
    two, so on a common denominator the determinant is an integer (the compiled test's last
    fallback)."""
    ratios = [v.as_integer_ratio() for v in (ax, ay, bx, by, px, py)]
    shift = max(d.bit_length() for _, d in ratios) - 1
    iax, iay, ibx, iby, ipx, ipy = (n << (shift - d.bit_length() + 1) for n, d in ratios)
    det = (iax - ipx) * (iby - ipy) - (iay - ipy) * (ibx - ipx)
    return (det > 0) - (det < 0)


def orient_sign(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> int:
    """Sign of (a - p) x (b - p) for one point: +1 left of a -> b, -1 right, 0 on the line."""
    return orient_one(ax, ay, bx, by, px, py)


def orient_signs(ax, ay, bx, by, px, py):
    """``orient_sign`` over numpy arrays (broadcast; int8), compiled and without the GIL."""
    return orient_many(ax, ay, bx, by, px, py)
