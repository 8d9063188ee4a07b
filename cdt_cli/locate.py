"""Point location: which convex cell holds a point, in O(1) per point and vectorised.

A uniform grid of buckets lists the cells whose bounding box meets each bucket; a point is then
tested against those few cells with exact half-plane inequalities (closed, with a tolerance of
a few ulps of the map's size, so that points on walls, cutlines and corners belong to every
cell they touch). Only numpy: the query command loads this without geometry libraries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .topology import Topology

# Points this close (relative to the map size) to a cell count as inside it.
REL_EPS = 1e-9
# Points located per vectorised pass (bounds the (point, cell, edge) temporaries).
CHUNK = 16384


@dataclass(eq=False)
class Locator:
    """Bucket grid over the cells plus each cell's half-planes (padded to the widest cell)."""

    origin: np.ndarray  # (2,) lower corner of the grid
    size: float  # bucket edge length
    shape: tuple[int, int]  # (nx, ny)
    bucket_ptr: np.ndarray  # (nx * ny + 1,) CSR into bucket_cells
    bucket_cells: np.ndarray  # cell ids
    planes: np.ndarray  # (C, K, 3): inside iff a x + b y <= c for every row
    plane_count: np.ndarray  # (C,) rows of each cell that are real edges (the rest pad)
    eps: float
    _py: tuple | None = None  # plain-Python copies for locate_one, made on first use

    def arrays(self) -> dict[str, np.ndarray]:
        """The structure as arrays, for the map file (``from_arrays`` reads them back)."""
        return {
            "loc_origin": np.asarray(self.origin, dtype="<f8"),
            "loc_size_eps": np.array([self.size, self.eps], dtype="<f8"),
            "loc_shape": np.array(self.shape, dtype="<i8"),
            "loc_bucket_ptr": np.asarray(self.bucket_ptr, dtype="<i8"),
            "loc_bucket_cells": np.asarray(self.bucket_cells, dtype="<i4"),
            "loc_planes": np.asarray(self.planes, dtype="<f8"),
            "loc_plane_count": np.asarray(self.plane_count, dtype="<i8"),
        }

    @classmethod
    def from_arrays(cls, a: dict[str, np.ndarray]) -> Locator:
        """Inverse of ``arrays`` (the caller has validated them)."""
        nx, ny = (int(v) for v in a["loc_shape"])
        size, eps = (float(v) for v in a["loc_size_eps"])
        return cls(
            origin=a["loc_origin"],
            size=size,
            shape=(nx, ny),
            bucket_ptr=a["loc_bucket_ptr"],
            bucket_cells=a["loc_bucket_cells"],
            planes=a["loc_planes"],
            plane_count=a["loc_plane_count"],
            eps=eps,
        )

    @classmethod
    def build(cls, topo: Topology) -> Locator:
        xy = topo.corners[topo.cell_corners]
        counts = np.diff(topo.cell_ptr)
        cell_of = np.repeat(np.arange(topo.n_cells), counts)
        lo = np.full((topo.n_cells, 2), np.inf)
        hi = np.full((topo.n_cells, 2), -np.inf)
        np.minimum.at(lo, cell_of, xy)
        np.maximum.at(hi, cell_of, xy)
        bmin, bmax = lo.min(axis=0), hi.max(axis=0)
        extent = float(max(bmax[0] - bmin[0], bmax[1] - bmin[1], 1e-12))
        eps = REL_EPS * max(extent, float(np.abs(np.concatenate([bmin, bmax])).max()), 1.0)
        n = int(np.clip(np.sqrt(topo.n_cells) * 2, 1, 2048))
        size = extent / n * (1 + 1e-9)
        nx = int(np.floor((bmax[0] - bmin[0]) / size)) + 1
        ny = int(np.floor((bmax[1] - bmin[1]) / size)) + 1
        i0 = np.floor((lo - eps - bmin) / size).astype(np.int64).clip(0, [nx - 1, ny - 1])
        i1 = np.floor((hi + eps - bmin) / size).astype(np.int64).clip(0, [nx - 1, ny - 1])
        spans = (i1 - i0 + 1).prod(axis=1)
        owner = np.repeat(np.arange(topo.n_cells), spans)
        k = np.arange(spans.sum()) - np.repeat(np.cumsum(spans) - spans, spans)
        w = (i1 - i0 + 1)[owner, 0]
        bx = i0[owner, 0] + k % w
        by = i0[owner, 1] + k // w
        bucket = by * nx + bx
        order = np.argsort(bucket, kind="stable")
        bucket_ptr = np.zeros(nx * ny + 1, dtype=np.int64)
        np.add.at(bucket_ptr, bucket + 1, 1)
        return cls(
            origin=bmin.astype(np.float64),
            size=float(size),
            shape=(nx, ny),
            bucket_ptr=np.cumsum(bucket_ptr),
            bucket_cells=owner[order].astype(np.int32),
            planes=_half_planes(topo),
            plane_count=np.diff(topo.cell_ptr).astype(np.int64),
            eps=float(eps),
        )

    def _pairs(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point index, candidate cell) for every candidate of every point."""
        nx, ny = self.shape
        ij = np.floor((pts - self.origin) / self.size)
        ok = np.isfinite(ij).all(axis=1)
        ok &= (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
        # points a hair outside the grid still count (eps)
        ij = np.where(np.isfinite(ij), ij, 0).astype(np.int64)
        ij[:, 0] = ij[:, 0].clip(0, nx - 1)
        ij[:, 1] = ij[:, 1].clip(0, ny - 1)
        b = ij[:, 1] * nx + ij[:, 0]
        start, stop = self.bucket_ptr[b], self.bucket_ptr[b + 1]
        cnt = np.where(np.isfinite(pts).all(axis=1), stop - start, 0)
        pidx = np.repeat(np.arange(len(pts)), cnt)
        off = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        cells = self.bucket_cells[np.repeat(start, cnt) + off]
        return pidx, cells

    def _inside(self, pts: np.ndarray, pidx: np.ndarray, cells: np.ndarray) -> np.ndarray:
        pl = self.planes[cells]
        p = pts[pidx]
        s = pl[:, :, 0] * p[:, None, 0] + pl[:, :, 1] * p[:, None, 1] - pl[:, :, 2]
        return (s <= self.eps).all(axis=1)

    def locate_all(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(point index, cell) for every cell whose closure holds each point, points in order.

        Works through the points in chunks so that memory stays bounded for any count.
        """
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        out_p, out_c = [], []
        for lo in range(0, len(pts), CHUNK):
            chunk = pts[lo : lo + CHUNK]
            pidx, cells = self._pairs(chunk)
            inside = self._inside(chunk, pidx, cells)
            out_p.append(pidx[inside] + lo)
            out_c.append(cells[inside])
        if not out_p:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int32)
        return np.concatenate(out_p), np.concatenate(out_c)

    def locate(self, pts: np.ndarray) -> np.ndarray:
        """Cell id of each (N, 2) point, -1 where no cell holds it (obstacle or outside)."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        pidx, cells = self.locate_all(pts)
        out = np.full(len(pts), -1, dtype=np.int64)
        # first containing cell per point: write in reverse so the first wins
        out[pidx[::-1]] = cells[::-1]
        return out

    def locate_one(self, x: float, y: float) -> list[int]:
        """Every cell holding one point, in plain Python: a few microseconds, no array overhead."""
        nx, ny = self.shape
        i = math.floor((x - self.origin[0]) / self.size)
        j = math.floor((y - self.origin[1]) / self.size)
        if not (0 <= i < nx and 0 <= j < ny):
            return self.cells_at((x, y))
        b = j * nx + i
        if self._py is None:
            self._py = (self.bucket_ptr.tolist(), self.bucket_cells.tolist(), {})
        ptr, cells, planes = self._py
        eps = self.eps
        found = []
        for c in cells[ptr[b] : ptr[b + 1]]:
            rows = planes.get(c)
            if rows is None:
                rows = planes[c] = self.planes[c, : self.plane_count[c]].tolist()
            for a, bb, cc in rows:
                if a * x + bb * y - cc > eps:
                    break
            else:
                found.append(c)
        return found

    def cells_at(self, pt: tuple[float, float]) -> list[int]:
        """Every cell whose closure holds the point (a point on a cutline or corner has several)."""
        pts = np.asarray([pt], dtype=np.float64)
        pidx, cells = self._pairs(pts)
        return sorted(set(cells[self._inside(pts, pidx, cells)].tolist()))


def _half_planes(topo: Topology) -> np.ndarray:
    """Outward edge normals of each counter-clockwise cell, as a x + b y <= c rows."""
    counts = np.diff(topo.cell_ptr)
    k = int(counts.max()) if len(counts) else 1
    planes = np.zeros((topo.n_cells, k, 3))
    planes[:, :, 2] = 1.0  # padding rows: 0 <= 1 always holds
    cell_of = np.repeat(np.arange(topo.n_cells), counts)
    pos = np.arange(len(topo.cell_corners)) - np.repeat(topo.cell_ptr[:-1], counts)
    nxt = np.arange(len(topo.cell_corners)) + 1
    nxt[topo.cell_ptr[1:] - 1] = topo.cell_ptr[:-1]
    p = topo.corners[topo.cell_corners]
    q = topo.corners[topo.cell_corners[nxt]]
    e = q - p
    length = np.hypot(e[:, 0], e[:, 1])
    length[length == 0] = 1.0
    # counter-clockwise: interior on the left; outward normal (e_y, -e_x)
    a, b = e[:, 1] / length, -e[:, 0] / length
    planes[cell_of, pos, 0] = a
    planes[cell_of, pos, 1] = b
    planes[cell_of, pos, 2] = a * p[:, 0] + b * p[:, 1]
    return planes
