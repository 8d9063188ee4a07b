"""GetGoal: the optimal path to any goal, from per-cell candidate arrays.

Corollary 1 of the paper: a goal x outside the start's cell is reached optimally by a straight
segment from a point of one of its cell's cutlines. With exact encoding sets that becomes a
closed form: for goal x in cell C,

    d(x) = min over candidates (r, J) of C of  g(r) + min over p in J of |r - p| + |p - x|

where the candidates are the envelope pieces on C's cutlines whose root lies strictly on the far
side (r sees all of J, and J sees all of convex C), every reflex corner of C (J = {r}), and the
start when C holds it. The inner minimum is branch-free: reflect x across J's line when it is on
r's side, intersect r -> x' with the line and clamp to J. The closed form itself is compiled
(``planning._getgoal.Planner``), one implementation for one goal, a batch and the distance field;
this module gathers the candidates and traces the paths.

Only numpy here: the query command must start fast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cdt_cli.geometry.predicates import orient_sign, orient_signs
from cdt_cli.mesh.topology import Topology
from cdt_cli.planning._getgoal import kernel_rows, root_path

# candidate columns
RX, RY, G, AX, AY, BX, BY = range(7)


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


def build_candidates(
    topo: Topology,
    start: tuple[float, float],
    start_cells: list[int],
    g: np.ndarray,
    piece_ptr: np.ndarray,
    piece_t: np.ndarray,
    piece_root: np.ndarray,
) -> Candidates:
    """Gather every cell's candidates from the envelopes (pieces CSR per cutline) and roots.

    Several starts: ``start`` is (K, 2) and ``start_cells`` a list of cell lists (roots V + k).
    """
    n = len(topo.corners)
    starts = np.asarray(start, dtype=np.float64).reshape(-1, 2)
    root_xy = np.vstack([topo.corners, starts])
    rows_cell: list[np.ndarray] = []
    rows: list[np.ndarray] = []
    roots: list[np.ndarray] = []

    # 1. envelope pieces, each offered to the cutline's cell(s) on the far side of its root
    counts = np.diff(piece_ptr)
    cut_of = np.repeat(np.arange(topo.n_cutlines), counts)
    a = topo.corners[topo.cutlines[cut_of, 0]]
    b = topo.corners[topo.cutlines[cut_of, 1]]
    d = b - a
    pa, pb = _on_cutline(a, b, piece_t[:, :1]), _on_cutline(a, b, piece_t[:, 1:2])
    rxy = root_xy[piece_root]
    # which side of its cutline a root is on, exactly: a root a hair off the cutline's line
    # (a start 1e-20 from a corner) is still strictly on one side
    side_r = orient_signs(a[:, 0], a[:, 1], b[:, 0], b[:, 1], rxy[:, 0], rxy[:, 1])
    cell_mid = _cell_centroids(topo)
    for k in (0, 1):
        cell = topo.cutline_cells[cut_of, k]
        m = cell_mid[cell]
        side_c = np.sign(d[:, 0] * (m[:, 1] - a[:, 1]) - d[:, 1] * (m[:, 0] - a[:, 0]))
        far = side_r * side_c < 0
        rows_cell.append(cell[far])
        rows.append(np.column_stack([rxy[far], g[piece_root[far]], pa[far], pb[far]]))
        roots.append(piece_root[far])

    # 2. reflex corners of each cell, and the start in its own cells
    cell_of = np.repeat(np.arange(topo.n_cells), np.diff(topo.cell_ptr))
    corner = topo.cell_corners
    keep = topo.corner_reflex[corner] & np.isfinite(g[corner])
    vx = root_xy[corner[keep]]
    rows_cell.append(cell_of[keep])
    rows.append(np.column_stack([vx, g[corner[keep]], vx, vx]))
    roots.append(corner[keep])
    for k, cells_k in enumerate([start_cells] if len(starts) == 1 else start_cells):
        sc = np.asarray(cells_k, dtype=np.int64)
        sxy = np.repeat(root_xy[n + k][None], len(sc), axis=0)
        rows_cell.append(sc)
        rows.append(np.column_stack([sxy, np.zeros(len(sc)), sxy, sxy]))
        roots.append(np.full(len(sc), n + k))

    cells = np.concatenate(rows_cell)
    order = np.argsort(cells, kind="stable")
    ptr = np.zeros(topo.n_cells + 1, dtype=np.int64)
    np.add.at(ptr, cells + 1, 1)
    return Candidates(
        ptr=np.cumsum(ptr),
        table=np.ascontiguousarray(np.concatenate(rows)[order]),
        root=np.concatenate(roots).astype(np.int32)[order],
    )


def _on_cutline(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Points a + t (b - a) of cutlines, exactly a (or b) where the computed point could only
    differ from that end by rounding: a piece end a few ulps from a corner is that corner, so a
    path turning there turns at the corner itself, not a rounding error beside it."""
    d = b - a
    p = a + t * d
    ulps = 4 * np.spacing(np.maximum(np.abs(a), np.abs(b)).max(axis=1, keepdims=True))
    reach = np.hypot(d[:, :1], d[:, 1:])
    p = np.where(t * reach <= ulps, a, p)
    return np.where((1 - t) * reach <= ulps, b, p)


def _cell_centroids(topo: Topology) -> np.ndarray:
    """A point strictly inside each convex cell (vertex mean)."""
    counts = np.diff(topo.cell_ptr)
    cell_of = np.repeat(np.arange(topo.n_cells), counts)
    s = np.zeros((topo.n_cells, 2))
    np.add.at(s, cell_of, topo.corners[topo.cell_corners])
    return s / counts[:, None]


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
    parents (-1 for a start); ``corners`` is the set of corner coordinates.
    """
    tail = []
    last = tuple(root_xy[root].tolist())
    if _is_turn(row, last, tuple(goal), tuple(via), corners):
        tail.append(via)
        last = tuple(via)
    if tuple(goal) != last or (parent[root] < 0 and not tail):
        tail.append(goal)
    return root_path(root_xy, parent, root, tail)


def _is_turn(row, last, goal, via, corners: set) -> bool:
    """Whether the path last -> via -> goal must keep ``via`` (see ``trace_path``)."""
    r = row.tolist()
    ends = ((r[AX], r[AY]), (r[BX], r[BY]))
    if via not in ends or via in (last, goal):
        return False
    (lx, ly), (gx, gy), (vx, vy) = last, goal, via
    if via in corners:
        return orient_sign(lx, ly, gx, gy, vx, vy) != 0 or not (
            min(lx, gx) <= vx <= max(lx, gx) and min(ly, gy) <= vy <= max(ly, gy)
        )
    cross = (lx - vx) * (gy - vy) - (ly - vy) * (gx - vx)
    return abs(cross) > 1e-12 * math.hypot(lx - vx, ly - vy) * math.hypot(gx - vx, gy - vy)


def cell_sequence(topo: Topology, locator, path: np.ndarray) -> list[int]:
    """The cells a local-frame path visits in order: its CDT encoding (the paper's Gamma).

    Walks each segment through the convex cells: in a cell the segment leaves where it first
    crosses an edge's line outward; the next cell is the one holding the exit point that the
    segment goes deepest into (corners and cutlines belong to several cells). An exit point
    rounded off every cell continues into the cells across the current cell's cutlines.
    """
    seq: list[int] = []
    for p, q in zip(path[:-1], path[1:], strict=True):
        d = q - p
        if not d.any():
            continue
        s, cur = 0.0, -1
        for _ in range(4 * topo.n_cells + 4):
            x = p + s * d
            cells = locator.cells_at((float(x[0]), float(x[1])))
            if not cells and cur >= 0:
                cells = _across_cutlines(topo, cur)
            best, best_exit = -1, s
            for c in cells:
                exit_s = _exit(locator.edge_xy[topo.cell_ptr[c] : topo.cell_ptr[c + 1]], p, d)
                if exit_s > best_exit + 1e-12:
                    best, best_exit = c, exit_s
            if best < 0:
                break
            if not seq or seq[-1] != best:
                seq.append(best)
            if best_exit >= 1.0:
                break
            s, cur = best_exit, best
    return seq


def _exit(edges: np.ndarray, p: np.ndarray, d: np.ndarray) -> float:
    """Parameter s where p + s d leaves the convex cell with these (ax, ay, bx, by) edges."""
    nx, ny = edges[:, 3] - edges[:, 1], edges[:, 0] - edges[:, 2]  # outward normals (ccw)
    nd = nx * d[0] + ny * d[1]
    slack = nx * (edges[:, 0] - p[0]) + ny * (edges[:, 1] - p[1])
    out = nd > 0
    return float(np.min(slack[out] / nd[out])) if out.any() else np.inf


def _across_cutlines(topo: Topology, cell: int) -> list[int]:
    """The cells that share a cutline with ``cell``."""
    cuts = topo.cell_edge_cutline[topo.cell_ptr[cell] : topo.cell_ptr[cell + 1]]
    pairs = topo.cutline_cells[cuts[cuts >= 0]]
    return sorted(set(pairs.ravel().tolist()) - {cell})
