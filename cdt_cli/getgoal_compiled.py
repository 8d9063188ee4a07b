"""GetGoal for large batches, compiled: point location and the closed form fused per goal
(and point location alone, for ``Map.locate`` on many points).

The same closed form as ``getgoal.best_one`` (plain Python, for a few goals), in one compiled
pass for batches of thousands of goals. This module imports numba, so it is loaded only for
large batches: a query process answering a few goals never compiles or loads it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .getgoal import Candidates
from .locate import Locator


def answer_batch(loc: Locator, cand: Candidates, goals: np.ndarray):
    """(length, row, via) for (N, 2) goals: the best candidate over every cell holding each."""
    c = cand.columns
    n = len(goals)
    length = np.full(n, np.inf)
    row = np.full(n, -1, dtype=np.int64)
    via = np.full((n, 2), np.nan)
    _answer(
        np.ascontiguousarray(goals, dtype=np.float64),
        *_grid(loc),
        cand.ptr,
        c["rx"],
        c["ry"],
        c["g"],
        c["ax"],
        c["ay"],
        c["dx"],
        c["dy"],
        c["inv_dd"],
        c["side_r"],
        length,
        row,
        via,
    )
    return length, row, via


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
        loc.planes,
        loc.plane_count,
        loc.eps,
    )


def locate_batch(loc: Locator, pts: np.ndarray) -> np.ndarray:
    """``Locator.locate`` for many points in one compiled pass (first holding cell, -1 none)."""
    out = np.full(len(pts), -1, dtype=np.int64)
    _locate(np.ascontiguousarray(pts, dtype=np.float64), *_grid(loc), out)
    return out


@njit(cache=True)
def _bucket(x, y, origin, size, nx, ny) -> int:
    bi = min(max(int(math.floor((x - origin[0]) / size)), 0), nx - 1)
    bj = min(max(int(math.floor((y - origin[1]) / size)), 0), ny - 1)
    return bj * nx + bi


@njit(cache=True)
def _holds(planes, plane_count, cell, x, y, eps) -> bool:
    for e in range(plane_count[cell]):
        if planes[cell, e, 0] * x + planes[cell, e, 1] * y - planes[cell, e, 2] > eps:
            return False
    return True


@njit(cache=True)
def _locate(pts, origin, size, nx, ny, bucket_ptr, bucket_cells, planes, plane_count, eps, out):
    for i in range(len(pts)):
        x, y = pts[i, 0], pts[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        b = _bucket(x, y, origin, size, nx, ny)
        for kb in range(bucket_ptr[b], bucket_ptr[b + 1]):
            if _holds(planes, plane_count, bucket_cells[kb], x, y, eps):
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
    planes,
    plane_count,
    eps,
    cand_ptr,
    rx,
    ry,
    g,
    ax,
    ay,
    dx,
    dy,
    inv,
    side,
    length,
    row,
    via,
):
    for i in range(len(pts)):
        x, y = pts[i, 0], pts[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        b = _bucket(x, y, origin, size, nx, ny)
        best, best_k, bqx, bqy = np.inf, -1, np.nan, np.nan
        for kb in range(bucket_ptr[b], bucket_ptr[b + 1]):
            cell = bucket_cells[kb]
            if not _holds(planes, plane_count, cell, x, y, eps):
                continue
            for k in range(cand_ptr[cell], cand_ptr[cell + 1]):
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
                t = min(max(t, 0.0), 1.0)
                qx, qy = ax[k] + t * dx[k], ay[k] + t * dy[k]
                v = g[k] + math.hypot(qx - rx[k], qy - ry[k]) + math.hypot(x - qx, y - qy)
                if v < best:
                    best, best_k, bqx, bqy = v, k, qx, qy
        if best_k >= 0:
            length[i] = best
            row[i] = best_k
            via[i, 0], via[i, 1] = bqx, bqy
