"""Point location: which convex cells hold a point, in O(1) per point, decided exactly.

A uniform grid of buckets lists the cells whose bounding box meets each bucket; a point is then
tested against those few cells with the orientation predicate of every cell edge: a point is in
a cell's closure iff it is on no edge's outer side, so a point on a wall, cutline or corner
belongs to every cell it touches, and a point off a boundary is decided by exact arithmetic on
its floats. No tolerance: a point a hair inside an obstacle, or past a pinch point, is never put
in a cell it is not in. The test itself is compiled (``mesh._locate.CellLocator``), shared with
GetGoal; this module holds the grid. Only numpy: the query command loads this without geometry
libraries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdt_cli.geometry.tolerances import BUCKET_GROWTH, LOCATE_BUCKET_MARGIN
from cdt_cli.mesh._locate import CellLocator
from cdt_cli.mesh.topology import Topology

#: Buckets an edge may cross on average (in rows plus columns) before the grid is made coarser.
BOUNDARY_BUCKETS = 8
_CHUNK = 1 << 16  # (edge, row) pairs rasterised at a time


@dataclass(eq=False)
class Locator:
    """Bucket grid over the cells, plus every cell's edges (flat, in the topology's order)."""

    origin: np.ndarray  # (2,) lower corner of the grid
    size: float  # bucket edge length
    shape: tuple[int, int]  # (nx, ny)
    bucket_ptr: np.ndarray  # (nx * ny + 1,) CSR into bucket_cells
    bucket_cells: np.ndarray  # cell ids
    cell_ptr: np.ndarray  # (C + 1,) the topology's cell CSR
    edge_xy: np.ndarray  # (sum, 4) ax, ay, bx, by of every cell edge, counter-clockwise
    edge_across: np.ndarray  # (sum,) the cell beyond each edge, -1 for a wall

    def __post_init__(self) -> None:
        self.cells = CellLocator(*self.kernel_args())

    def __getstate__(self) -> dict:
        """The grid's arrays only: the compiled ``CellLocator`` cannot be pickled, and is rebuilt
        from them where the locator is unpickled (a Dask worker, another process)."""
        return {k: v for k, v in self.__dict__.items() if k != "cells"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__post_init__()

    def kernel_args(self) -> tuple:
        """The grid in the types the compiled kernels take (``mesh._locate.CellLocator``)."""
        nx, ny = self.shape
        return (
            np.ascontiguousarray(self.origin, dtype=np.float64),
            float(self.size),
            nx,
            ny,
            np.ascontiguousarray(self.bucket_ptr, dtype=np.int64),
            np.ascontiguousarray(self.bucket_cells, dtype=np.int32),
            np.ascontiguousarray(self.cell_ptr, dtype=np.int64),
            np.ascontiguousarray(self.edge_xy, dtype=np.float64),
            np.ascontiguousarray(self.edge_across, dtype=np.int32),
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """The grid as arrays, for the map file (``from_arrays`` reads them back)."""
        return {
            "loc_origin": np.asarray(self.origin, dtype="<f8"),
            "loc_size": np.array([self.size], dtype="<f8"),
            "loc_shape": np.array(self.shape, dtype="<i8"),
            "loc_bucket_ptr": np.asarray(self.bucket_ptr, dtype="<i8"),
            "loc_bucket_cells": np.asarray(self.bucket_cells, dtype="<i4"),
        }

    @classmethod
    def from_arrays(cls, a: dict[str, np.ndarray], topo: Topology) -> Locator:
        """Inverse of ``arrays`` (the caller has validated them); edges come from ``topo``."""
        nx, ny = (int(v) for v in a["loc_shape"])
        return cls(
            origin=a["loc_origin"],
            size=float(a["loc_size"][0]),
            shape=(nx, ny),
            bucket_ptr=a["loc_bucket_ptr"],
            bucket_cells=a["loc_bucket_cells"],
            cell_ptr=np.asarray(topo.cell_ptr, dtype=np.int64),
            edge_xy=topo.cell_edges(),
            edge_across=topo.cell_edge_across(),
        )

    @classmethod
    def build(cls, topo: Topology) -> Locator:
        """The grid, with each cell listed in every bucket the cell itself meets.

        Listing a cell in the buckets of its bounding box instead costs cells x box area: a
        star obstacle's long thin fan cells each span hundreds of buckets (a 10k-vertex star
        gave 12 million entries). Here each cell is rasterised row by row (its x-extent in
        every bucket row, from its edges clipped to the row), and the grid is made coarser
        until the cells' boundaries cross at most ``BOUNDARY_BUCKETS`` buckets an edge: the
        lists then hold at most one entry a bucket (cells are interior-disjoint) plus a few an
        edge, linear in the map's size whatever the shape of its cells.
        """
        edges = topo.cell_edges()
        edge_cell = np.repeat(np.arange(topo.n_cells), np.diff(topo.cell_ptr))
        lo = np.minimum(edges[:, :2], edges[:, 2:])
        hi = np.maximum(edges[:, :2], edges[:, 2:])
        bmin, bmax = lo.min(axis=0), hi.max(axis=0)
        extent = float(max(bmax[0] - bmin[0], bmax[1] - bmin[1]))
        n = int(np.clip(np.sqrt(topo.n_cells) * 2, 1, 2048))
        # the edges' L1 length in buckets grows linearly with n: shrink n until it fits
        length = float((hi - lo).sum()) / extent if extent > 0 else 0.0
        if length * n > BOUNDARY_BUCKETS * len(edges):
            n = max(1, int(BOUNDARY_BUCKETS * len(edges) / length))
        size = extent / n * (1 + BUCKET_GROWTH) if extent > 0 else 1.0
        nx = int(np.floor((bmax[0] - bmin[0]) / size)) + 1
        ny = int(np.floor((bmax[1] - bmin[1]) / size)) + 1
        # every float step below errs by far less than this margin, so a point of a cell is in
        # the widened range of its bucket row, and floor((x - origin) / size), monotone in x,
        # puts it in a listed bucket whatever its rounding
        margin = LOCATE_BUCKET_MARGIN * size + 16 * float(np.spacing(np.abs(edges).max()))
        grid = (bmin, size, nx, ny, margin)
        row0 = _index(lo[:, 1] - margin, bmin[1], size, ny)
        rows = _index(hi[:, 1] + margin, bmin[1], size, ny) - row0 + 1
        # cells in chunks of about _CHUNK (edge, row) pairs bound the temporary arrays
        cell_ptr = np.asarray(topo.cell_ptr, dtype=np.int64)
        pairs = np.cumsum(np.add.reduceat(rows, cell_ptr[:-1]))
        cuts = np.searchsorted(pairs, np.arange(_CHUNK, pairs[-1], _CHUNK), side="right")
        chunks = np.unique(np.r_[0, cuts, topo.n_cells])
        parts = [
            _row_spans(edges, edge_cell, lo, hi, row0, rows, grid, cell_ptr[a], cell_ptr[b])
            for a, b in zip(chunks[:-1], chunks[1:], strict=True)
        ]
        cell, row, c0, c1 = (np.concatenate(p) for p in zip(*parts, strict=True))
        spans = c1 - c0 + 1
        owner = np.repeat(cell.astype(np.int32), spans)
        bucket = np.arange(spans.sum()) - np.repeat(np.cumsum(spans) - spans, spans)
        bucket += np.repeat(row.astype(np.int64) * nx + c0, spans)
        order = np.argsort(bucket, kind="stable")  # cells in id order within a bucket
        counts = np.bincount(bucket, minlength=nx * ny)
        return cls(
            origin=bmin.astype(np.float64),
            size=float(size),
            shape=(nx, ny),
            bucket_ptr=np.r_[0, np.cumsum(counts)].astype(np.int64),
            bucket_cells=owner[order],
            cell_ptr=cell_ptr,
            edge_xy=edges,
            edge_across=topo.cell_edge_across(),
        )

    def locate(self, pts: np.ndarray) -> np.ndarray:
        """Cell id of each (N, 2) point (the first that holds it), -1 where none does."""
        pts = np.ascontiguousarray(np.asarray(pts, dtype=np.float64).reshape(-1, 2))
        out = np.full(len(pts), -1, dtype=np.int64)
        self.cells.locate(pts, out)
        return out

    def locate_one(self, x: float, y: float) -> list[int]:
        """Every cell holding one point, in bucket order ([] outside the free space)."""
        return self.cells.locate_one(float(x), float(y))

    def cells_at(self, pt: tuple[float, float]) -> list[int]:
        """Every cell whose closure holds the point (a point on a cutline or corner has several)."""
        return sorted(self.locate_one(float(pt[0]), float(pt[1])))


def _row_spans(edges, edge_cell, lo, hi, row0, rows, grid, e0: int, e1: int):
    """(cell, row, first column, last column) of every bucket row the cells of edges
    e0..e1-1 meet (whole cells), sorted by cell and row: a convex cell's x-extent in a row is
    that of its edges' parts clipped to the row, widened by the grid's margin."""
    origin, size, nx, ny, margin = grid
    counts = rows[e0:e1]
    e = np.repeat(np.arange(e0, e1), counts)
    row = np.arange(len(e)) - np.repeat(np.cumsum(counts) - counts, counts) + row0[e]
    y0 = np.maximum(lo[e, 1], origin[1] + row * size - margin)
    y1 = np.minimum(hi[e, 1], origin[1] + (row + 1) * size + margin)
    xa, xb = _x_at(edges[e], y0, 0.0), _x_at(edges[e], y1, 1.0)
    col0 = _index(np.minimum(xa, xb) - margin, origin[0], size, nx)
    col1 = _index(np.maximum(xa, xb) + margin, origin[0], size, nx)
    key = edge_cell[e] * ny + row
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    cell, row = np.divmod(key[first], ny)
    c0 = np.minimum.reduceat(col0[order], first)
    c1 = np.maximum.reduceat(col1[order], first)
    return tuple(a.astype(np.int32) for a in (cell, row, c0, c1))


def _index(v: np.ndarray, origin: float, size: float, n: int) -> np.ndarray:
    """The bucket index of each coordinate along one axis, clipped to the grid."""
    return np.floor((v - origin) / size).astype(np.int64).clip(0, n - 1)


def _x_at(edges: np.ndarray, y: np.ndarray, flat: float) -> np.ndarray:
    """x of each edge at height y (clamped to the edge); a horizontal edge gives the point at
    parameter ``flat`` (0 at the lower row bound, 1 at the upper: both its ends)."""
    ax, ay, bx, by = edges.T
    dy = by - ay
    t = np.divide(y - ay, dy, out=np.full_like(y, flat), where=dy != 0).clip(0.0, 1.0)
    return ax + t * (bx - ax)
