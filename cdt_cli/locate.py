"""Point location: which convex cells hold a point, in O(1) per point, decided exactly.

A uniform grid of buckets lists the cells whose bounding box meets each bucket; a point is then
tested against those few cells with the orientation predicate of every cell edge: a point is in
a cell's closure iff it is on no edge's outer side, so a point on a wall, cutline or corner
belongs to every cell it touches, and a point off a boundary is decided by exact arithmetic on
its floats. No tolerance: a point a hair inside an obstacle, or past a pinch point, is never put
in a cell it is not in. The test itself is compiled (``kernels.getgoal.Cells``), shared with
GetGoal; this module holds the grid. Only numpy: the query command loads this without geometry
libraries.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kernels.getgoal import Cells
from .topology import Topology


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

    def __post_init__(self) -> None:
        self.cells = Cells(*self.kernel_args())

    def kernel_args(self) -> tuple:
        """The grid in the types the compiled kernels take (``kernels.getgoal.Cells``)."""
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
            edge_xy=cell_edges(topo),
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
        extent = float(max(bmax[0] - bmin[0], bmax[1] - bmin[1]))
        n = int(np.clip(np.sqrt(topo.n_cells) * 2, 1, 2048))
        size = extent / n * (1 + 1e-9) if extent > 0 else 1.0
        nx = int(np.floor((bmax[0] - bmin[0]) / size)) + 1
        ny = int(np.floor((bmax[1] - bmin[1]) / size)) + 1
        # a cell is listed in every bucket its closed bounding box meets; a point's bucket is
        # computed by the same monotone float operations, so a point in the box never falls
        # in a bucket that does not list the cell
        i0 = np.floor((lo - bmin) / size).astype(np.int64).clip(0, [nx - 1, ny - 1])
        i1 = np.floor((hi - bmin) / size).astype(np.int64).clip(0, [nx - 1, ny - 1])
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
            cell_ptr=np.asarray(topo.cell_ptr, dtype=np.int64),
            edge_xy=cell_edges(topo),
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


def cell_edges(topo: Topology) -> np.ndarray:
    """(ax, ay, bx, by) of every cell edge in the topology's flat order (counter-clockwise)."""
    nxt = np.arange(len(topo.cell_corners)) + 1
    nxt[topo.cell_ptr[1:] - 1] = topo.cell_ptr[:-1]
    p = topo.corners[topo.cell_corners]
    q = topo.corners[topo.cell_corners[nxt]]
    return np.ascontiguousarray(np.hstack([p, q]), dtype=np.float64)
