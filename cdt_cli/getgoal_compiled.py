"""GetGoal and point location for large batches, compiled: one pass over the goals.

Each goal's bucket cells are tested with the same float filter as ``Locator.locate_one``;
a goal that the filter cannot decide for some cell (a goal within rounding of a cell edge) is
left to the plain-Python path, which decides it exactly. The closed form runs the same
operations as ``getgoal.best_over`` in the same order, so batch lengths equal single-goal
lengths bit for bit. This module imports numba, so it is loaded only for large batches: a query
process answering a few goals never compiles or loads it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .getgoal import CLAMP_PENALTY, Candidates, best_over
from .locate import Locator
from .predicates import ERRBOUND

# _holds results
_OUT, _IN, _UNSURE = 0, 1, 2


def answer_batch(loc: Locator, cand: Candidates, goals: np.ndarray):
    """(length, row, via) for (N, 2) local goals: the best candidate over every cell holding
    each (local lengths)."""
    c = cand.columns
    goals = np.ascontiguousarray(goals, dtype=np.float64)
    n = len(goals)
    length = np.full(n, np.inf)
    row = np.full(n, -1, dtype=np.int64)
    via = np.full((n, 2), np.nan)
    unsure = np.zeros(n, dtype=np.bool_)
    key = np.full(n, np.inf)  # the ranking value of each goal's best candidate so far
    names = ("rx", "ry", "g", "ax", "ay", "bx", "by", "dx", "dy", "inv_dd", "side_r")
    _answer(goals, *_grid(loc), cand.ptr, *[c[k] for k in names], length, key, row, via, unsure)
    for i in np.flatnonzero(unsure).tolist():
        x, y = goals[i].tolist()
        length[i], row[i], via[i, 0], via[i, 1] = best_over(cand, loc.locate_one(x, y), x, y)
    return length, row, via


def locate_batch(loc: Locator, pts: np.ndarray) -> np.ndarray:
    """``Locator.locate`` for many points in one compiled pass (first holding cell, -1 none)."""
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    out = np.full(len(pts), -1, dtype=np.int64)
    unsure = np.zeros(len(pts), dtype=np.bool_)
    _locate(pts, *_grid(loc), out, unsure)
    idx = np.flatnonzero(unsure)
    if len(idx):
        out[idx] = loc.locate(pts[idx])
    return out


def _grid(loc: Locator) -> tuple:
    """The locator's arrays in the order the kernels take them."""
    nx, ny = loc.shape
    return (
        loc.origin,
        loc.size,
        nx,
        ny,
        loc.bucket_ptr,
        loc.bucket_cells,
        loc.cell_ptr,
        loc.edge_xy,
    )


@njit(cache=True)
def _bucket(x, y, origin, size, nx, ny) -> int:
    bi = min(max(int(math.floor((x - origin[0]) / size)), 0), nx - 1)
    bj = min(max(int(math.floor((y - origin[1]) / size)), 0), ny - 1)
    return bj * nx + bi


@njit(cache=True)
def _holds(cell_ptr, edge_xy, cell, x, y) -> int:
    """_IN, _OUT, or _UNSURE when only exact arithmetic can tell (``Locator.locate_one``)."""
    unsure = False
    for e in range(cell_ptr[cell], cell_ptr[cell + 1]):
        ax, ay, bx, by = edge_xy[e, 0], edge_xy[e, 1], edge_xy[e, 2], edge_xy[e, 3]
        left = (ax - x) * (by - y)
        right = (ay - y) * (bx - x)
        if left > 0.0:
            if right <= 0.0:
                continue
            bound = ERRBOUND * (left + right)
        elif left < 0.0:
            if right >= 0.0:
                return _OUT
            bound = -ERRBOUND * (left + right)
        else:
            bound = math.inf
        det = left - right
        if det > bound:
            continue
        if det < -bound:
            return _OUT
        if not ((ax == x or by == y) and (ay == y or bx == x)):
            unsure = True
    return _UNSURE if unsure else _IN


@njit(cache=True)
def _locate(pts, origin, size, nx, ny, bucket_ptr, bucket_cells, cell_ptr, edge_xy, out, unsure):
    for i in range(len(pts)):
        x, y = pts[i, 0], pts[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        b = _bucket(x, y, origin, size, nx, ny)
        for kb in range(bucket_ptr[b], bucket_ptr[b + 1]):
            h = _holds(cell_ptr, edge_xy, bucket_cells[kb], x, y)
            if h == _UNSURE:
                unsure[i] = True
                break
            if h == _IN:
                out[i] = bucket_cells[kb]
                break


@njit(cache=True)
def _answer(
    pts,
    origin,
    size,
    nx,
    ny,
    bucket_ptr,
    bucket_cells,
    cell_ptr,
    edge_xy,
    cand_ptr,
    rx,
    ry,
    g,
    ax,
    ay,
    bx,
    by,
    dx,
    dy,
    inv,
    side,
    length,
    key,
    row,
    via,
    unsure,
):
    for i in range(len(pts)):
        x, y = pts[i, 0], pts[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        b = _bucket(x, y, origin, size, nx, ny)
        for kb in range(bucket_ptr[b], bucket_ptr[b + 1]):
            cell = bucket_cells[kb]
            h = _holds(cell_ptr, edge_xy, cell, x, y)
            if h == _UNSURE:
                unsure[i] = True
                break
            if h == _OUT:
                continue
            for k in range(cand_ptr[cell], cand_ptr[cell + 1]):
                ux, uy = x - rx[k], y - ry[k]
                if g[k] + math.sqrt(ux * ux + uy * uy) >= key[i]:
                    continue
                xa, ya = x - ax[k], y - ay[k]
                sx = dx[k] * ya - dy[k] * xa
                kk = 2.0 * sx * inv[k] if side[k] * sx > 0 else 0.0
                rax, ray = rx[k] - ax[k], ry[k] - ay[k]
                wx = xa + kk * dy[k] - rax
                wy = ya - kk * dx[k] - ray
                den = dx[k] * wy - dy[k] * wx
                t = (
                    (rax * wy - ray * wx) / den
                    if den != 0.0
                    else (xa * dx[k] + ya * dy[k]) * inv[k]
                )
                if 0.0 < t < 1.0:
                    qx, qy, penalty = ax[k] + t * dx[k], ay[k] + t * dy[k], 1.0
                elif t <= 0.0:
                    qx, qy, penalty = ax[k], ay[k], CLAMP_PENALTY
                else:
                    qx, qy, penalty = bx[k], by[k], CLAMP_PENALTY
                ex, ey, fx, fy = qx - rx[k], qy - ry[k], x - qx, y - qy
                v = g[k] + math.sqrt(ex * ex + ey * ey) + math.sqrt(fx * fx + fy * fy)
                if v * penalty < key[i]:
                    key[i] = v * penalty
                    length[i] = v
                    row[i] = k
                    via[i, 0], via[i, 1] = qx, qy
