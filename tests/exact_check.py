"""Exact (rational) membership tests on a map's input polygons, independent of ``cdt_cli``.

Polygons are lists of rings of ``Fraction`` vertices (shell first, then holes), read from the
floats of the input itself. A point is free when it is in the closed free space (on an edge
counts); a segment is free when every point of it is (it may run along edges and touch
vertices; passing through a pinch point is not told apart here, the oracle does that).
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

Ring = list[tuple[Fraction, Fraction]]
Rings = list[Ring]  # shell, then holes


def rings_of(poly) -> Rings:
    """The exact rings of a shapely polygon (its float coordinates, as rationals)."""
    return [
        [(Fraction(x), Fraction(y)) for x, y in list(r.coords)[:-1]]
        for r in (poly.exterior, *poly.interiors)
    ]


def _cross(a, b, p) -> Fraction:
    return (a[0] - p[0]) * (b[1] - p[1]) - (a[1] - p[1]) * (b[0] - p[0])


def on_segment(a, b, p) -> bool:
    """p on the closed segment a -> b (rational points)."""
    return (
        _cross(a, b, p) == 0
        and min(a[0], b[0]) <= p[0] <= max(a[0], b[0])
        and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])
    )


def _ring_position(ring: Ring, p) -> int:
    """+1 strictly inside the ring, 0 on it, -1 strictly outside (crossing number)."""
    inside = False
    for i, a in enumerate(ring):
        b = ring[(i + 1) % len(ring)]
        if on_segment(a, b, p):
            return 0
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if p[0] < x:
                inside = not inside
    return 1 if inside else -1


def covers(polys: Sequence[Rings], p) -> bool:
    """p in the closed free space of the polygons."""
    p = (Fraction(p[0]), Fraction(p[1]))
    for rings in polys:
        if _ring_position(rings[0], p) >= 0 and all(_ring_position(h, p) <= 0 for h in rings[1:]):
            return True
    return False


def segment_free(polys: Sequence[Rings], a, b) -> bool:
    """Every point of the segment a -> b is in the closed free space: its ends are, and so is
    the midpoint of every piece between consecutive points where it meets a polygon's edge."""
    a, b = (Fraction(a[0]), Fraction(a[1])), (Fraction(b[0]), Fraction(b[1]))
    d = (b[0] - a[0], b[1] - a[1])
    ts = {Fraction(0), Fraction(1)}
    for rings in polys:
        for ring in rings:
            for i, u in enumerate(ring):
                v = ring[(i + 1) % len(ring)]
                e = (v[0] - u[0], v[1] - u[1])
                den = d[0] * e[1] - d[1] * e[0]
                if den != 0:
                    w = (u[0] - a[0], u[1] - a[1])
                    t = (w[0] * e[1] - w[1] * e[0]) / den
                    s = (w[0] * d[1] - w[1] * d[0]) / den
                    if 0 <= t <= 1 and 0 <= s <= 1:
                        ts.add(t)
                else:  # parallel: the edge's ends where they lie on the segment
                    dd = d[0] * d[0] + d[1] * d[1]
                    for q in (u, v):
                        if dd and on_segment(a, b, q):
                            ts.add(((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / dd)
    ts = sorted(ts)
    mids = [(t0 + t1) / 2 for t0, t1 in zip(ts, ts[1:], strict=False)]
    return all(covers(polys, (a[0] + t * d[0], a[1] + t * d[1])) for t in [*ts, *mids])
