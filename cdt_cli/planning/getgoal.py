"""GetGoal: the optimal path to any goal, from per-cell candidate arrays.

Corollary 1 of the paper: a goal x outside the start's cell is reached optimally by a straight
segment from a point of one of its cell's cutlines. With exact encoding sets that becomes a
closed form: for goal x in cell C,

    d(x) = min over candidates (r, J) of C of  g(r) + min over p in J of |r - p| + |p - x|

where the candidates are the envelope pieces on C's cutlines whose root lies strictly on the far
side (r sees all of J, and J sees all of convex C), every reflex corner of C (J = {r}), and the
start when C holds it. The inner minimum is branch-free: reflect x across J's line when it is on
r's side, intersect r -> x' with the line and clamp to J. The closed form itself is compiled
(``planning._getgoal.GoalEvaluator``), one implementation for one goal, a batch and the
distance field; this module gathers the candidates and traces the paths.

Only numpy here: the query command must start fast.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdt_cli.mesh.topology import Topology
from cdt_cli.planning._getgoal import kernel_rows, trace


@dataclass(eq=False)
class Candidates:
    """Per-cell CSR of candidates: ``table[ptr[c]:ptr[c+1]]`` rows (rx, ry, g, ax, ay, bx, by)."""

    ptr: np.ndarray  # (C + 1,) int64
    table: np.ndarray  # (M, 7) float64
    root: np.ndarray  # (M,) int32 root id (V = the start)
    _rows: np.ndarray | None = None

    @property
    def kernel_rows(self) -> np.ndarray:
        """(M, 11) one row per candidate for the compiled closed form, with what does not
        depend on the goal precomputed: rx, ry, g, ax, ay, bx, by, dx, dy, 1 / |d|^2 (0 for a
        point interval) and the root's side of J's line, (b - a) x (r - a)."""
        if self._rows is None:
            self._rows = kernel_rows(np.ascontiguousarray(self.table, dtype=np.float64))
        return self._rows


def root_sides(
    topo: Topology, root: np.ndarray, root_xy: np.ndarray, parent: np.ndarray
) -> np.ndarray:
    """(M, 6) float64 per candidate: its root's ring neighbours a, b (ax, ay, bx, by; NaN for
    a start), what ``_getgoal.into_obstacle`` needs to keep a path out of the root's own
    obstacle; then the root's parent (NaN for none), what ``_chain.drawn_length`` needs to
    tell whether the drawn path passes the root straight. ``root_xy`` and ``parent``: every
    root's (``Init._roots``)."""
    prev, nxt = topo.ring_neighbours()
    root = np.asarray(root, dtype=np.int64)
    out = np.full((len(root), 6), np.nan)
    corner = root < len(topo.corners)
    r = root[corner]
    out[corner, 0:2] = topo.corners[prev[r]]
    out[corner, 2:4] = topo.corners[nxt[r]]
    up = np.asarray(parent, dtype=np.int64)[root]
    out[up >= 0, 4:6] = root_xy[up[up >= 0]]
    return out


def build_candidates(
    topo: Topology,
    start: tuple[float, float],
    start_cells: list[int],
    g: np.ndarray,
    piece_ptr: np.ndarray,
    piece_t: np.ndarray,
    piece_root: np.ndarray,
) -> Candidates:
    """Gather every cell's candidates from the envelopes (pieces CSR per cutline) and roots:
    each piece offered to the cutline's cell(s) on the far side of its root (decided exactly),
    every reflex corner of a cell, each start in its own cells. Compiled
    (``planning._candidates.gather``): the memory is the table, about 60 bytes a candidate.

    Several starts: ``start`` is (K, 2) and ``start_cells`` a list of cell lists (roots V + k).
    """
    from cdt_cli.planning._candidates import gather

    starts = np.asarray(start, dtype=np.float64).reshape(-1, 2)
    per_start = [start_cells] if len(starts) == 1 else start_cells
    start_ptr = np.cumsum([0] + [len(c) for c in per_start]).astype(np.int64)
    flat = [int(c) for cs in per_start for c in cs]

    def i32(a):
        return np.ascontiguousarray(a, dtype=np.int32)

    ptr, table, root = gather(
        np.ascontiguousarray(topo.corners, dtype=np.float64),
        i32(topo.cutlines),
        i32(topo.cutline_cells),
        _cell_sides(topo),
        np.ascontiguousarray(topo.cell_ptr, dtype=np.int64),
        i32(topo.cell_corners),
        np.ascontiguousarray(topo.corner_reflex, dtype=bool).view(np.uint8),
        np.ascontiguousarray(piece_ptr, dtype=np.int64),
        np.ascontiguousarray(piece_t, dtype=np.float64),
        i32(piece_root),
        np.vstack([topo.corners, starts]),
        np.ascontiguousarray(g, dtype=np.float64),
        start_ptr,
        np.asarray(flat, dtype=np.int64),
    )
    return Candidates(ptr=ptr, table=table, root=root)


def _cell_sides(topo: Topology) -> np.ndarray:
    """(E, 2) int8: the side of cutline a -> b that each of its two cells lies on (+1 left),
    from the topology alone, so exactly: a cell is counter-clockwise, so it lies left of the
    cutline when its boundary runs a -> b along it, right when b -> a."""
    counts = np.diff(topo.cell_ptr)
    edge = np.flatnonzero(topo.cell_edge_cutline >= 0)
    cut = topo.cell_edge_cutline[edge]
    cell = np.repeat(np.arange(topo.n_cells), counts)[edge]
    starts_at_a = np.all(
        topo.corners[topo.cell_corners[edge]] == topo.corners[topo.cutlines[cut, 0]], axis=1
    )
    out = np.zeros(topo.cutline_cells.shape, np.int8)
    out[cut, (topo.cutline_cells[cut, 1] == cell).astype(np.intp)] = np.where(starts_at_a, 1, -1)
    return out


def trace_path(
    goal: tuple[float, float],
    via: tuple[float, float],
    root: int,
    row: np.ndarray,
    root_xy: np.ndarray,
    parent: np.ndarray,
    corners: set,
) -> np.ndarray:
    """Waypoints start -> ... -> root -> (via) -> goal of one answered goal.

    ``row`` is the candidate's table row. ``via`` can be a turn only when the closed form
    clamped it to an end of the candidate's interval J (else it lies on the segment root ->
    goal). At an end of J that is a cutline end (a corner of the free space) it is kept unless
    it lies exactly on that segment, however small the turn: dropping it would cut the corner.
    At an end of J inside the cutline (a crossover of two envelope pieces, in the open free
    space) it is kept unless the turn there is below rounding (1e-12 rad), where the exact
    path is the straight one through the crossover and the computed crossover is a rounding
    error beside it. ``root_xy`` is the (V + K, 2) array of roots, ``parent`` their int32
    parents (-1 for a start); ``corners`` is the set of corner coordinates. Compiled
    (``planning._getgoal.trace``), the one tracing of every way of asking.
    """
    return trace(
        np.ascontiguousarray(root_xy, dtype=np.float64),
        np.ascontiguousarray(parent, dtype=np.int32),
        root,
        np.ascontiguousarray(row, dtype=np.float64),
        goal[0],
        goal[1],
        via[0],
        via[1],
        corners,
    )
