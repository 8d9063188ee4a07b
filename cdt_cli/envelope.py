"""The exact encoding set of one cutline: a lower envelope of distance pieces.

On a cutline p(t) = A + t (B - A), t in [0, 1], the optimal distance from the start is
d(p) = min over pieces (t0, t1, r) with t in [t0, t1] of g(r) + |r - p(t)|. Each piece's root r
(the start or a reflex corner) sees its whole interval, so a piece is both a distance and a real
path: the root is the apex of the homotopy class's funnel (the paper's Algorithm 4, solved in
closed form). ``improve`` answers "where does a new root strictly improve this envelope?"
exactly, splitting at the crossovers of two pieces (at most two per pair).

Envelopes live in one growable pool of plain arrays, passed to every function: ``pt`` (rows
(t0, t1)) and ``proot`` (each row's root); cutline c's pieces, sorted by t0, are rows
``start[c] : start[c] + count[c]``, and ``replace`` writes an updated list at the end of the
pool (``used`` rows so far), reallocating it when full.
Compiled with numba: SetInit spends its time here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# A new root must beat the envelope by this relative margin to replace it: ties are pruned,
# which is exact (a tied point is reached at least as well by the piece already there).
REL_TOL = 1e-12


@njit(cache=True)
def _dist(line: np.ndarray, t: float, x: float, y: float) -> float:
    return math.hypot(line[0] + t * line[2] - x, line[1] + t * line[3] - y)


@njit(cache=True)
def _nearest(line: np.ndarray, s0: float, s1: float, x: float, y: float) -> float:
    """Distance from (x, y) to the part [s0, s1] of the line."""
    t = ((x - line[0]) * line[2] + (y - line[1]) * line[3]) / line[4]
    return _dist(line, min(max(t, s0), s1), x, y)


@njit(cache=True)
def _polish(line, t, rx, ry, gr, qx, qy, gq) -> float:
    """Newton steps on the unsquared difference g_r + |r - p| - g_q - |q - p|."""
    ax, ay, dx, dy = line[0], line[1], line[2], line[3]
    for _ in range(4):
        px, py = ax + t * dx, ay + t * dy
        dr = math.hypot(px - rx, py - ry)
        dq = math.hypot(px - qx, py - qy)
        if dr == 0.0 or dq == 0.0:
            break
        dh = (dx * (px - rx) + dy * (py - ry)) / dr - (dx * (px - qx) + dy * (py - qy)) / dq
        if dh == 0.0:
            break
        step = (gr + dr - gq - dq) / dh
        t -= step
        if abs(step) < 1e-16:
            break
    return t


@njit(cache=True)
def crossings(line, rx, ry, gr, qx, qy, gq, lo, hi, out) -> int:
    """Write the parameters in (lo, hi) where g_r + |r - p| = g_q + |q - p| to ``out``.

    Squaring twice gives a quadratic; its roots lose digits at map coordinates of 1e3-1e4, so
    each is polished by Newton steps on the unsquared difference. A spurious root only adds a
    split point, which the caller classifies by midpoints. Returns how many (0-2), sorted.
    """
    ax, ay, dx, dy, a = line[0], line[1], line[2], line[3], line[4]
    # |X - p(t)|^2 = a t^2 + b t + c with b = -2 D.(X - A), c = |X - A|^2
    br = -2.0 * (dx * (rx - ax) + dy * (ry - ay))
    cr = (rx - ax) ** 2 + (ry - ay) ** 2
    bq = -2.0 * (dx * (qx - ax) + dy * (qy - ay))
    cq = (qx - ax) ** 2 + (qy - ay) ** 2
    k = gq - gr
    m = br - bq
    n = cr - cq - k * k
    cand = np.empty(2)
    nc = 0
    if k == 0.0:
        if m != 0.0:
            cand[0] = -n / m
            nc = 1
    else:
        k4 = 4.0 * k * k
        qa = m * m - k4 * a
        qb = 2.0 * m * n - k4 * bq
        qc = n * n - k4 * cq
        if abs(qa) <= 1e-14 * (abs(qb) + abs(qc)):
            if qb != 0.0:
                cand[0] = -qc / qb
                nc = 1
        else:
            disc = qb * qb - 4.0 * qa * qc
            if disc >= 0.0:
                s = math.sqrt(disc)
                w = -0.5 * (qb + math.copysign(s, qb))
                if w != 0.0:
                    cand[0] = w / qa
                    cand[1] = qc / w
                    nc = 2
                else:
                    cand[0] = 0.0
                    nc = 1
            elif disc > -1e-12 * qb * qb:
                cand[0] = -qb / (2.0 * qa)
                nc = 1
    found = 0
    span = hi - lo
    for i in range(nc):
        t = cand[i]
        if not math.isfinite(t) or t < lo - span or t > hi + span:
            continue
        t = _polish(line, t, rx, ry, gr, qx, qy, gq)
        if lo < t < hi:
            out[found] = t
            found += 1
    if found == 2 and out[1] < out[0]:
        out[0], out[1] = out[1], out[0]
    return found


@njit(cache=True)
def _add(won: np.ndarray, nwon: int, u0: float, u1: float) -> int:
    """Append [u0, u1] to the sorted won list, merging with the last interval."""
    if u1 <= u0:
        return nwon
    if nwon > 0 and won[nwon - 1, 1] >= u0:
        won[nwon - 1, 1] = max(won[nwon - 1, 1], u1)
        return nwon
    won[nwon, 0] = u0
    won[nwon, 1] = u1
    return nwon + 1


@njit(cache=True)
def improve(pt, proot, start, count, c, line, lo, hi, r, xy, g, won) -> int:
    """Where root ``r`` strictly improves cutline ``c``'s envelope on [lo, hi].

    Writes the won intervals (sorted, merged) to ``won`` and returns how many. The envelope is
    not changed here (see ``replace``). ``xy``/``g`` hold every root's position and distance.
    """
    rx, ry, gr = xy[r, 0], xy[r, 1], g[r]
    nwon = 0
    cursor = lo
    cuts = np.empty(4)
    tmp = np.empty(2)
    s = start[c]
    for k in range(s, s + count[c]):
        t0, t1, q = pt[k, 0], pt[k, 1], proot[k]
        if t1 <= lo:
            continue
        if t0 >= hi:
            break
        if t0 > cursor:
            nwon = _add(won, nwon, cursor, t0)
        s0, s1 = max(t0, lo), min(t1, hi)
        if s1 > s0:
            qx, qy, gq = xy[q, 0], xy[q, 1], g[q]
            # both distances are convex along the line: bound them before solving crossings
            new_hi = gr + max(_dist(line, s0, rx, ry), _dist(line, s1, rx, ry))
            old_hi = gq + max(_dist(line, s0, qx, qy), _dist(line, s1, qx, qy))
            if gr + _nearest(line, s0, s1, rx, ry) >= old_hi:
                cursor = max(cursor, t1)
                continue
            if new_hi < (gq + _nearest(line, s0, s1, qx, qy)) * (1 - REL_TOL):
                nwon = _add(won, nwon, s0, s1)
                cursor = max(cursor, t1)
                continue
            nc = crossings(line, rx, ry, gr, qx, qy, gq, s0, s1, tmp)
            cuts[0] = s0
            for i in range(nc):
                cuts[i + 1] = tmp[i]
            cuts[nc + 1] = s1
            for i in range(nc + 1):
                u0, u1 = cuts[i], cuts[i + 1]
                tm = 0.5 * (u0 + u1)
                new = gr + _dist(line, tm, rx, ry)
                old = gq + _dist(line, tm, qx, qy)
                if new < old - REL_TOL * old:
                    nwon = _add(won, nwon, u0, u1)
        cursor = max(cursor, t1)
    if cursor < hi:
        nwon = _add(won, nwon, cursor, hi)
    return nwon


@njit(cache=True)
def _emit_won(pt, proot, out, won, w, nwon, upto, r):
    """Write the won intervals that start at or before ``upto`` (in order) for root ``r``."""
    while w < nwon and won[w, 0] <= upto:
        pt[out, 0], pt[out, 1], proot[out] = won[w, 0], won[w, 1], r
        out += 1
        w += 1
    return out, w


@njit(cache=True)
def replace(pt, proot, start, count, used, c, r, won, nwon):
    """Cut the won intervals out of cutline c's envelope and insert them for root ``r``.

    Writes the new list at the end of the pool (growing it when full) and returns the pool
    arrays (maybe reallocated) and the new used length.
    """
    s, n = start[c], count[c]
    need = used + n + 2 * nwon + n * nwon + 1
    if need > len(pt):
        cap = max(2 * len(pt), need)
        pt2 = np.empty((cap, 2))
        pr2 = np.empty(cap, dtype=np.int64)
        pt2[:used] = pt[:used]
        pr2[:used] = proot[:used]
        pt, proot = pt2, pr2
    out = used
    w = 0  # next won interval to emit (merged in by t0)
    for k in range(s, s + n):
        t0, t1, q = pt[k, 0], pt[k, 1], proot[k]
        cur = t0
        for i in range(nwon):
            u0, u1 = won[i, 0], won[i, 1]
            if u1 <= cur or u0 >= t1:
                continue
            if u0 > cur:
                out, w = _emit_won(pt, proot, out, won, w, nwon, cur, r)
                pt[out, 0], pt[out, 1], proot[out] = cur, u0, q
                out += 1
            cur = max(cur, u1)
        if cur < t1:
            out, w = _emit_won(pt, proot, out, won, w, nwon, cur, r)
            pt[out, 0], pt[out, 1], proot[out] = cur, t1, q
            out += 1
    out, w = _emit_won(pt, proot, out, won, w, nwon, np.inf, r)
    start[c] = used
    count[c] = out - used
    return pt, proot, out
