"""The exact encoding set of one cutline: a lower envelope of distance pieces.

On a cutline p(t) = A + t (B - A), t in [0, 1], the optimal distance from the start is
d(p) = min over pieces (t0, t1, r) with t in [t0, t1] of g(r) + |r - p(t)|. Each piece's root r
(the start or a reflex corner) sees its whole interval, so a piece is both a distance and a real
path: the root is the apex of the homotopy class's funnel (the paper's Algorithm 4, solved in
closed form). This module keeps one such envelope and answers "where does a new root strictly
improve it?" exactly, splitting at the crossovers of two pieces (at most two per pair).

Scalar pure-Python on purpose: envelopes hold a handful of pieces and the work is branchy.
"""

from __future__ import annotations

import math

# A new root must beat the envelope by this relative margin to replace it: ties are pruned,
# which is exact (a tied point is reached at least as well by the piece already there).
REL_TOL = 1e-12


class Line:
    """A cutline's geometry, p(t) = (ax + t dx, ay + t dy)."""

    __slots__ = ("ax", "ay", "dx", "dy", "dd")

    def __init__(self, ax: float, ay: float, bx: float, by: float) -> None:
        self.ax, self.ay = ax, ay
        self.dx, self.dy = bx - ax, by - ay
        self.dd = self.dx * self.dx + self.dy * self.dy

    def dist(self, t: float, rx: float, ry: float) -> float:
        return math.hypot(self.ax + t * self.dx - rx, self.ay + t * self.dy - ry)

    def nearest(self, s0: float, s1: float, rx: float, ry: float) -> float:
        """Distance from (rx, ry) to the part [s0, s1] of the line."""
        t = ((rx - self.ax) * self.dx + (ry - self.ay) * self.dy) / self.dd
        return self.dist(min(max(t, s0), s1), rx, ry)


def _crossings(
    line: Line, r: tuple[float, float, float], q: tuple[float, float, float], lo: float, hi: float
) -> list[float]:
    """Parameters in (lo, hi) where g_r + |r - p| = g_q + |q - p|.

    Squaring twice gives a quadratic; its roots lose digits at map coordinates of 1e3-1e4, so
    each is polished by Newton steps on the unsquared difference. A spurious root only adds a
    split point, which the caller classifies by midpoints.
    """
    rx, ry, gr = r
    qx, qy, gq = q
    ax, ay, dx, dy, a = line.ax, line.ay, line.dx, line.dy, line.dd
    # |X - p(t)|^2 = a t^2 + b t + c with b = -2 D.(X - A), c = |X - A|^2
    br = -2.0 * (dx * (rx - ax) + dy * (ry - ay))
    cr = (rx - ax) ** 2 + (ry - ay) ** 2
    bq = -2.0 * (dx * (qx - ax) + dy * (qy - ay))
    cq = (qx - ax) ** 2 + (qy - ay) ** 2
    k = gq - gr
    m = br - bq
    n = cr - cq - k * k
    roots: list[float] = []
    if k == 0.0:
        if m != 0.0:
            roots.append(-n / m)
    else:
        k4 = 4.0 * k * k
        qa = m * m - k4 * a
        qb = 2.0 * m * n - k4 * bq
        qc = n * n - k4 * cq
        if abs(qa) <= 1e-14 * (abs(qb) + abs(qc)):
            if qb != 0.0:
                roots.append(-qc / qb)
        else:
            disc = qb * qb - 4.0 * qa * qc
            if disc >= 0.0:
                s = math.sqrt(disc)
                # numerically stable pair
                w = -0.5 * (qb + math.copysign(s, qb))
                if w != 0.0:
                    roots.append(w / qa)
                    roots.append(qc / w)
                else:
                    roots.append(0.0)
            elif disc > -1e-12 * qb * qb:
                roots.append(-qb / (2.0 * qa))
    out = []
    span = hi - lo
    for t in roots:
        if not math.isfinite(t) or t < lo - span or t > hi + span:
            continue
        for _ in range(4):
            px, py = ax + t * dx, ay + t * dy
            dr = math.hypot(px - rx, py - ry)
            dq = math.hypot(px - qx, py - qy)
            h = gr + dr - gq - dq
            if dr == 0.0 or dq == 0.0:
                break
            dh = (dx * (px - rx)) / dr + (dy * (py - ry)) / dr
            dh -= (dx * (px - qx)) / dq + (dy * (py - qy)) / dq
            if dh == 0.0:
                break
            step = h / dh
            t -= step
            if abs(step) < 1e-16:
                break
        if lo < t < hi:
            out.append(t)
    out.sort()
    return out


def improve(
    pieces: list[list],
    line: Line,
    lo: float,
    hi: float,
    root: int,
    r: tuple[float, float, float],
    roots: list[tuple[float, float, float]],
) -> list[tuple[float, float]]:
    """Insert root ``root`` (x, y, g = ``r``) on [lo, hi] where it is strictly better.

    ``pieces`` is the envelope, a sorted list of disjoint ``[t0, t1, root]`` (gaps are
    unreached); it is updated in place. ``roots[i]`` is (x, y, g) of root i. Returns the
    intervals won by the new root, sorted and merged.
    """
    rx, ry, gr = r
    won: list[tuple[float, float]] = []

    def add(u0: float, u1: float) -> None:
        if u1 <= u0:
            return
        if won and won[-1][1] >= u0:
            won[-1] = (won[-1][0], max(won[-1][1], u1))
        else:
            won.append((u0, u1))

    cursor = lo
    for t0, t1, q in pieces:
        if t1 <= lo:
            continue
        if t0 >= hi:
            break
        if t0 > cursor:
            add(cursor, t0)
        s0, s1 = max(t0, lo), min(t1, hi)
        if s1 > s0:
            qr = roots[q]
            qx, qy, gq = qr
            # both distances are convex along the line: bound them before solving crossings
            new_hi = gr + max(line.dist(s0, rx, ry), line.dist(s1, rx, ry))
            old_hi = gq + max(line.dist(s0, qx, qy), line.dist(s1, qx, qy))
            if gr + line.nearest(s0, s1, rx, ry) >= old_hi:
                cursor = max(cursor, t1)
                continue
            if new_hi < (gq + line.nearest(s0, s1, qx, qy)) * (1 - REL_TOL):
                add(s0, s1)
                cursor = max(cursor, t1)
                continue
            cuts = [s0, *_crossings(line, r, qr, s0, s1), s1]
            for u0, u1 in zip(cuts, cuts[1:], strict=False):
                tm = 0.5 * (u0 + u1)
                new = gr + line.dist(tm, rx, ry)
                old = qr[2] + line.dist(tm, qr[0], qr[1])
                if new < old - REL_TOL * old:
                    add(u0, u1)
        cursor = max(cursor, t1)
    if cursor < hi:
        add(cursor, hi)
    if won:
        _replace(pieces, won, root)
    return won


def _replace(pieces: list[list], won: list[tuple[float, float]], root: int) -> None:
    """Cut the won intervals out of the envelope and insert them for ``root``."""
    out: list[list] = []
    for t0, t1, q in pieces:
        cur = t0
        for u0, u1 in won:
            if u1 <= cur or u0 >= t1:
                continue
            if u0 > cur:
                out.append([cur, u0, q])
            cur = max(cur, u1)
        if cur < t1:
            out.append([cur, t1, q])
    out.extend([u0, u1, root] for u0, u1 in won)
    out.sort(key=lambda p: p[0])
    pieces[:] = out
