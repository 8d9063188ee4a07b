"""scikit-fmm: a distance field from the start over cdt's free space on the pixel raster.

The raster samples cdt's polygons at pixel centres (``peers.free_raster(..., erode=False)``);
blocked pixels are masked. The zero level set is a circle of radius ``R0`` around the start,
so the travel distance of a pixel centre is the field value plus ``R0``.
"""

from __future__ import annotations

import time

import numpy as np

R0 = 1.5  # radius of the initial front, in pixels


def run(free: np.ndarray, start, order: int = 2) -> tuple[float, np.ma.MaskedArray]:
    """(seconds, distance field in pixels; masked where blocked or not reached)."""
    import skfmm

    h, w = free.shape
    xs = np.arange(w) + 0.5 - start[0]
    ys = np.arange(h)[:, None] + 0.5 - start[1]
    phi = np.ma.MaskedArray(np.hypot(xs, ys) - R0, mask=~free)
    t0 = time.perf_counter()
    d = skfmm.distance(phi, dx=1.0, order=order)
    return time.perf_counter() - t0, d + R0


def errors(
    field: np.ma.MaskedArray, exact_at, start, n: int, seed: int = 0, near: float = 10.0
) -> dict:
    """Relative error of the field against exact lengths at ``n`` sampled free pixel centres.

    ``exact_at(points)`` gives cdt's lengths. Pixels within ``near`` of the start are left out:
    the initial front dominates their error and says nothing about the method.
    """
    ok = ~np.ma.getmaskarray(field)
    ys, xs = np.nonzero(ok)
    pts = np.c_[xs + 0.5, ys + 0.5]
    keep = np.hypot(pts[:, 0] - start[0], pts[:, 1] - start[1]) > near
    pts, ys, xs = pts[keep], ys[keep], xs[keep]
    idx = np.random.default_rng(seed).choice(len(pts), min(n, len(pts)), replace=False)
    exact = exact_at(pts[idx])
    approx = np.asarray(field[ys[idx], xs[idx]])
    fin = np.isfinite(exact)
    rel = np.abs(approx[fin] - exact[fin]) / exact[fin]
    return {
        "median_rel": float(np.median(rel)),
        "max_rel": float(rel.max()),
        "samples": int(fin.sum()),
    }
