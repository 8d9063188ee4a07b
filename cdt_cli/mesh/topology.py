"""The topology graph X_tp: convex cells of the free space joined by cutlines.

This is the contract between the dissection (which builds it), the map file (which stores it)
and SetInit / GetGoal (which plan on it). Everything is flat numpy arrays so that it
serialises as raw bytes and loads without geometry libraries.

Conventions:
- *Corners* are the vertices of the free-space boundary rings, one entry per ring occurrence.
  A pinch point (free space touching itself at a single point, e.g. two obstacles meeting at a
  corner) appears once per wedge, with equal coordinates: paths never pass through it.
- Cells are convex polygons listed counter-clockwise (positive shoelace area in the map's
  coordinates), in CSR form: the corners of cell ``i`` are
  ``cell_corners[cell_ptr[i]:cell_ptr[i + 1]]``; edge ``k`` of the flat array runs from
  ``cell_corners[k]`` to the next corner of the same cell (cyclically) and is either a wall
  (``cell_edge_cutline[k] == -1``) or a cutline shared with exactly one other cell.
- Rings (free-space boundaries) are CSR too: ``ring_corners[ring_ptr[j]:ring_ptr[j + 1]]``,
  exterior rings counter-clockwise, hole rings clockwise; ``ring_component[j]`` is the
  connected component of free space the ring bounds.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

ARRAY_DTYPES: dict[str, str] = {
    "corners": "<f8",
    "corner_reflex": "|b1",
    "ring_ptr": "<i8",
    "ring_corners": "<i4",
    "ring_component": "<i4",
    "ring_is_hole": "|b1",
    "cell_ptr": "<i8",
    "cell_corners": "<i4",
    "cell_edge_cutline": "<i4",
    "cutlines": "<i4",
    "cutline_cells": "<i4",
    "cell_component": "<i4",
    "component_holes": "<i4",
    "bounds": "<f8",
}


@dataclass(eq=False)
class Topology:
    """Convex dissection of the free space (see the module docstring for conventions)."""

    corners: np.ndarray  # (V, 2) float64
    corner_reflex: np.ndarray  # (V,) bool: interior angle in free space > 180 degrees
    ring_ptr: np.ndarray  # (R + 1,) int64
    ring_corners: np.ndarray  # (sum,) int32
    ring_component: np.ndarray  # (R,) int32
    ring_is_hole: np.ndarray  # (R,) bool
    cell_ptr: np.ndarray  # (C + 1,) int64
    cell_corners: np.ndarray  # (sum,) int32, counter-clockwise per cell
    cell_edge_cutline: np.ndarray  # (sum,) int32, cutline id or -1 for a wall
    cutlines: np.ndarray  # (E, 2) int32 corner ids of the two ends
    cutline_cells: np.ndarray  # (E, 2) int32 the two cells it joins
    cell_component: np.ndarray  # (C,) int32
    component_holes: np.ndarray  # (K,) int32 independent obstacles per component
    bounds: np.ndarray  # (4,) float64 xmin, ymin, xmax, ymax of the map domain

    @property
    def n_cells(self) -> int:
        return len(self.cell_ptr) - 1

    @property
    def n_cutlines(self) -> int:
        return len(self.cutlines)

    @property
    def n_components(self) -> int:
        return len(self.component_holes)

    @property
    def has_steiner(self) -> bool:
        """Whether some corners are on no ring (the Steiner rings of mesh/fans.py)."""
        return len(self.corners) > len(self.ring_corners)

    def cell_edge_next(self) -> np.ndarray:
        """Slot of each cell edge's far corner: edge k runs from ``cell_corners[k]`` to
        ``cell_corners[cell_edge_next()[k]]``, the next corner of its cell."""
        return next_in_polygon(self.cell_ptr)

    def cell_edge_across(self) -> np.ndarray:
        """(sum,) int32 the cell on the other side of each cell edge: the cutline's other cell,
        -1 for a wall (what a walk along a segment from cell to cell reads)."""
        cut = np.asarray(self.cell_edge_cutline, dtype=np.int64)
        own = np.repeat(np.arange(self.n_cells), np.diff(self.cell_ptr))
        across = np.full(len(cut), -1, dtype=np.int32)
        joined = cut >= 0
        pair = np.asarray(self.cutline_cells, dtype=np.int32)[cut[joined]]
        across[joined] = np.where(pair[:, 0] == own[joined], pair[:, 1], pair[:, 0])
        return across

    def ring_edge_next(self) -> np.ndarray:
        """As ``cell_edge_next``, along the boundary rings (``ring_corners``)."""
        return next_in_polygon(self.ring_ptr)

    def corner_component(self) -> np.ndarray:
        """(V,) each corner's free-space component, from the ring it lies on (-1 for a corner
        on no ring, a Steiner point)."""
        comp = np.full(len(self.corners), -1, dtype=np.int64)
        comp[self.ring_corners] = np.repeat(self.ring_component, np.diff(self.ring_ptr))
        return comp

    def pinch_corners(self) -> np.ndarray:
        """(V,) whether each corner shares its point with another: a pinch, one corner per
        wedge, which no path passes through."""
        _, inverse, counts = np.unique(
            self.corners, axis=0, return_inverse=True, return_counts=True
        )
        return counts[inverse.reshape(-1)] > 1

    def ring_neighbours(self) -> tuple[np.ndarray, np.ndarray]:
        """(prev, next) int32 corner of every ring corner along its boundary ring (free space
        on the left of prev -> corner -> next); -1 for a corner on no ring (a Steiner point)."""
        ptr = np.asarray(self.ring_ptr, dtype=np.int64)
        ids = np.asarray(self.ring_corners, dtype=np.int64)
        prev = np.full(len(self.corners), -1, dtype=np.int32)
        nxt = np.full(len(self.corners), -1, dtype=np.int32)
        after = ids[next_in_polygon(ptr)]
        nxt[ids] = after
        prev[after] = ids
        return prev, nxt

    def cell_edges(self) -> np.ndarray:
        """(E, 4) float64 (ax, ay, bx, by) of every cell edge in the flat order (ccw)."""
        p = self.corners[self.cell_corners]
        q = self.corners[self.cell_corners[self.cell_edge_next()]]
        return np.ascontiguousarray(np.hstack([p, q]), dtype=np.float64)

    def cell(self, i: int) -> np.ndarray:
        """Corner ids of cell ``i``, counter-clockwise."""
        return self.cell_corners[self.cell_ptr[i] : self.cell_ptr[i + 1]]

    def cell_polygon(self, i: int) -> np.ndarray:
        """(n, 2) coordinates of cell ``i``."""
        return self.corners[self.cell(i)]

    def ring(self, j: int) -> np.ndarray:
        return self.ring_corners[self.ring_ptr[j] : self.ring_ptr[j + 1]]

    def arrays(self) -> dict[str, np.ndarray]:
        """Every field as a contiguous array of its canonical dtype (for serialisation)."""
        return {
            f.name: np.ascontiguousarray(getattr(self, f.name), dtype=ARRAY_DTYPES[f.name])
            for f in fields(self)
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> Topology:
        return cls(**{f.name: arrays[f.name] for f in fields(cls)})


def next_in_polygon(ptr: np.ndarray) -> np.ndarray:
    """For polygons stored flat with CSR pointers ``ptr``, the slot of the next corner of the
    same polygon for every slot (the last corner wraps to the first)."""
    nxt = np.arange(1, int(ptr[-1]) + 1)
    nxt[ptr[1:] - 1] = ptr[:-1]
    return nxt
