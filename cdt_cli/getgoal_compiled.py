"""GetGoal for large batches, compiled: the closed form over every (goal, cell) pair.

Point location is ``Locator.locate_all`` (vectorised, exact); this kernel then runs the same
operations as ``getgoal.best_over`` (plain Python, for a few goals) in the same order, so the
lengths of a batch equal single-goal lengths bit for bit. This module imports numba, so it is
loaded only for large batches: a query process answering a few goals never compiles or loads
it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .getgoal import Candidates
from .locate import CHUNK, Locator


def answer_batch(loc: Locator, cand: Candidates, goals: np.ndarray):
    """(length, row, via) for (N, 2) local goals: the best candidate over every cell holding
    each (local lengths)."""
    c = cand.columns
    goals = np.ascontiguousarray(goals, dtype=np.float64)
    n = len(goals)
    length = np.full(n, np.inf)
    row = np.full(n, -1, dtype=np.int64)
    via = np.full((n, 2), np.nan)
    names = ("rx", "ry", "g", "ax", "ay", "bx", "by", "dx", "dy", "inv_dd", "side_r")
    cols = [c[k] for k in names]
    for lo in range(0, n, CHUNK):
        pidx, cells = loc.locate_all(goals[lo : lo + CHUNK])
        _answer(goals, pidx + lo, cells.astype(np.int64), cand.ptr, *cols, length, row, via)
    return length, row, via


@njit(cache=True)
def _answer(
    pts, pidx, pcell, cand_ptr, rx, ry, g, ax, ay, bx, by, dx, dy, inv, side, length, row, via
):
    for p in range(len(pidx)):
        i, cell = pidx[p], pcell[p]
        x, y = pts[i, 0], pts[i, 1]
        best = length[i]
        for k in range(cand_ptr[cell], cand_ptr[cell + 1]):
            ux, uy = x - rx[k], y - ry[k]
            if g[k] + math.sqrt(ux * ux + uy * uy) >= best:
                continue
            xa, ya = x - ax[k], y - ay[k]
            sx = dx[k] * ya - dy[k] * xa
            kk = 2.0 * sx * inv[k] if side[k] * sx > 0 else 0.0
            rax, ray = rx[k] - ax[k], ry[k] - ay[k]
            wx = xa + kk * dy[k] - rax
            wy = ya - kk * dx[k] - ray
            den = dx[k] * wy - dy[k] * wx
            if den != 0.0:
                t = (rax * wy - ray * wx) / den
            else:
                t = (xa * dx[k] + ya * dy[k]) * inv[k]
            if t <= 0.0:
                qx, qy = ax[k], ay[k]
            elif t >= 1.0:
                qx, qy = bx[k], by[k]
            else:
                qx, qy = ax[k] + t * dx[k], ay[k] + t * dy[k]
            ex, ey, fx, fy = qx - rx[k], qy - ry[k], x - qx, y - qy
            v = g[k] + math.sqrt(ex * ex + ey * ey) + math.sqrt(fx * fx + fy * fy)
            if v < best:
                best = v
                length[i] = v
                row[i] = k
                via[i, 0], via[i, 1] = qx, qy
