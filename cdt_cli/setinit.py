"""SetInit: the exact optimal encoding set of every cutline for one start point.

The paper (Algorithms 1-3) grows the encoding sets outward from the start's cutlines and
rewires them until no set changes, sampling each cutline every 2 pixels. Here the sets are
exact: the encoding set of cutline c is the lower envelope of pieces g(r) + |r - p| (see
``envelope``), and the envelopes are filled by a Dijkstra over *roots* (the start, then reflex
corners, in order of their optimal distance g):

- settling root r gives every reflex corner of r's cells (its *fan*) a candidate distance at
  once, since a convex cell is visible from its own points;
- r then propagates visibility *windows* out of its fan: a window is an interval of a cutline
  seen from r; entering the next convex cell it projects onto that cell's other cutlines
  (the cone from r narrowing at every cutline), and every reflex corner inside the cone gets a
  candidate g(r) + |r - v| (decrease-key, parent r);
- at each cutline a window keeps only the part where r strictly improves that cutline's
  envelope and stops where nothing is left. This pruning is exact: a point beyond a pruned part
  is reached at least as well through the envelope there.

A window carries the exact interval it saw (stored in envelopes, so every stored piece is truly
visible from its root) and a slightly widened one used only to propagate, so that rounding at a
crossover can never lose a corner's only optimal candidate.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .envelope import improve, replace
from .errors import CdtError
from .locate import Locator
from .topology import Topology

# Widening of propagated windows, in cutline parameter units.
MARGIN = 1e-9
# Cones narrower than this (relative cross product) are dropped: a zero-width window sees
# nothing that the corner at its tip does not see once it is a root itself.
MIN_WIDTH = 1e-14


@dataclass
class CellGraph:
    """Per-cell adjacency of a topology as flat CSR arrays, for the compiled propagation."""

    xy: np.ndarray  # (V + 1, 2) corner coordinates; the last row is the start's
    reflex_ptr: np.ndarray  # cell -> its reflex corners
    reflex_ids: np.ndarray
    edge_ptr: np.ndarray  # cell -> its cutline edges
    edge_cut: np.ndarray
    edge_other: np.ndarray  # the cell across each such edge
    fan_ptr: np.ndarray  # corner -> the cells that contain it
    fan_cells: np.ndarray
    lines: np.ndarray  # (E, 5) per cutline: ax, ay, dx, dy, dx^2 + dy^2

    @classmethod
    def build(cls, topo: Topology) -> CellGraph:
        counts = np.diff(topo.cell_ptr)
        cell_of = np.repeat(np.arange(topo.n_cells), counts)
        corner = topo.cell_corners.astype(np.int64)
        refl = topo.corner_reflex[corner]
        cut = topo.cell_edge_cutline.astype(np.int64)
        is_cut = cut >= 0
        cc = topo.cutline_cells.astype(np.int64)
        other = np.where(
            cc[cut[is_cut], 0] == cell_of[is_cut], cc[cut[is_cut], 1], cc[cut[is_cut], 0]
        )
        order = np.argsort(corner, kind="stable")
        a = topo.corners[topo.cutlines[:, 0]]
        d = topo.corners[topo.cutlines[:, 1]] - a
        return cls(
            xy=np.vstack([topo.corners, np.zeros((1, 2))]),
            reflex_ptr=_ptr(cell_of[refl], topo.n_cells),
            reflex_ids=corner[refl],
            edge_ptr=_ptr(cell_of[is_cut], topo.n_cells),
            edge_cut=cut[is_cut],
            edge_other=other,
            fan_ptr=_ptr(corner[order], len(topo.corners)),
            fan_cells=cell_of[order].astype(np.int64),
            lines=np.column_stack([a, d, (d * d).sum(axis=1)]),
        )


def _ptr(owner: np.ndarray, n: int) -> np.ndarray:
    """CSR pointers for items grouped (sorted) by ``owner`` in 0..n-1."""
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(ptr, owner + 1, 1)
    return np.cumsum(ptr)


@dataclass
class EncodingSets:
    """SetInit's result: root distances and parents, and every cutline's envelope.

    Root ids: 0..V-1 are the map's corners, V + k is start k (one start: V alone).
    """

    start: tuple[float, float]  # the first start
    start_cells: list[int]  # the cells holding the first start
    g: np.ndarray  # (V + K,) root distances (inf: not a root or unreached); g[V + k] = 0
    parent: np.ndarray  # (V + K,) parent root, -1 for the starts and for unreached
    piece_ptr: np.ndarray  # (E + 1,) cutline -> its envelope pieces
    piece_t: np.ndarray  # (P, 2) interval [t0, t1] of each piece on its cutline
    piece_root: np.ndarray  # (P,) root of each piece
    stats: dict = field(default_factory=dict)
    starts: np.ndarray | None = None  # (K, 2) every start, in order
    cells_of_starts: list[list[int]] | None = None  # the cells holding each start


def set_init(
    topo: Topology, graph: CellGraph, locator: Locator, start: tuple[float, float]
) -> EncodingSets:
    """Run SetInit from ``start`` (a free point of the map, in the topology's frame)."""
    return set_init_sources(topo, graph, locator, [start])


def set_init_sources(topo: Topology, graph: CellGraph, locator: Locator, starts) -> EncodingSets:
    """SetInit from several starts at once: a Dijkstra seeded with all of them (g = 0 each).

    Every envelope then holds the distance to the *nearest* start, and a root chain ends at
    the start it came from, so each answer names its source.
    """
    pts = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0:
        raise CdtError("no start given")
    cells: list[list[int]] = []
    for sx, sy in pts.tolist():
        if not (math.isfinite(sx) and math.isfinite(sy)):
            raise CdtError(f"start ({sx}, {sy}) is not a finite point")
        found = locator.cells_at((sx, sy))
        if not found:
            raise CdtError(f"start ({sx:g}, {sy:g}) is not in free space")
        cells.append(list(found))
    xy = np.vstack([graph.xy[:-1], pts])
    start_ptr = np.cumsum([0] + [len(c) for c in cells]).astype(np.int64)
    g, parent, piece_ptr, piece_t, piece_root, counts = _propagate(
        xy,
        start_ptr,
        np.asarray([c for cs in cells for c in cs], dtype=np.int64),
        graph.reflex_ptr,
        graph.reflex_ids,
        graph.edge_ptr,
        graph.edge_cut,
        graph.edge_other,
        graph.fan_ptr,
        graph.fan_cells,
        graph.lines,
        MARGIN,
        MIN_WIDTH,
    )
    stats = {
        "roots_settled": int(counts[0]),
        "windows": int(counts[1]),
        "envelope_updates": int(counts[2]),
        "pieces": len(piece_root),
        "encodings": len(np.unique(piece_root)),
    }
    return EncodingSets(
        (float(pts[0, 0]), float(pts[0, 1])),
        cells[0],
        g,
        parent.astype(np.int32),
        piece_ptr,
        piece_t,
        piece_root.astype(np.int32),
        stats,
        pts,
        cells,
    )


@njit(cache=True)
def _relax(v, r, d, xy, g, parent, done, heap) -> None:
    nd = d + math.hypot(xy[v, 0] - xy[r, 0], xy[v, 1] - xy[r, 1])
    if nd < g[v] and not done[v]:
        g[v] = nd
        parent[v] = r
        heapq.heappush(heap, (nd, v))


@njit(cache=True)
def _clip(line, rx, ry, e0x, e0y, e1x, e1y, sg, out) -> bool:
    """Part [u0, u1] of cutline ``line`` inside the cone from (rx, ry) between rays e0, e1."""
    u0, u1 = 0.0, 1.0
    qx, qy = line[0] - rx, line[1] - ry
    ex, ey = qx + line[2], qy + line[3]
    # f(u) = sg * cross(e0, X(u) - R) >= 0 and sg * cross(X(u) - R, e1) >= 0, linear in u
    for f0, f1 in (
        (sg * (e0x * qy - e0y * qx), sg * (e0x * ey - e0y * ex)),
        (sg * (qx * e1y - qy * e1x), sg * (ex * e1y - ey * e1x)),
    ):
        if f0 < 0.0 and f1 < 0.0:
            return False
        if f0 < 0.0:
            u0 = max(u0, f0 / (f0 - f1))
        elif f1 < 0.0:
            u1 = min(u1, f0 / (f0 - f1))
    if u1 <= u0:
        return False
    out[0], out[1] = u0, u1
    return True


@njit(cache=True)
def _propagate(
    xy,
    start_ptr,
    start_cells,
    reflex_ptr,
    reflex_ids,
    edge_ptr,
    edge_cut,
    edge_other,
    fan_ptr,
    fan_cells,
    lines,
    margin,
    min_width,
):
    """Dijkstra over roots; settling a root propagates its windows through the cells.

    Roots n..n+K-1 are the K starts (start k lies in ``start_cells[start_ptr[k]:...]``).
    """
    n_starts = len(start_ptr) - 1
    n = len(xy) - n_starts  # the first start's root id
    n_cut = len(lines)
    g = np.full(n + n_starts, np.inf)
    parent = np.full(n + n_starts, -1, dtype=np.int64)
    done = np.zeros(n + n_starts, dtype=np.bool_)
    g[n:] = 0.0
    # envelope pool
    cap = 4 * n_cut + 16
    pt = np.empty((cap, 2))
    proot = np.empty(cap, dtype=np.int64)
    start = np.zeros(n_cut, dtype=np.int64)
    count = np.zeros(n_cut, dtype=np.int64)
    used = 0
    won = np.empty((16, 2))
    # window stack: (cutline, cell entered) and (lo, hi, plo, phi)
    st_i = np.empty((64, 2), dtype=np.int64)
    st_f = np.empty((64, 4))
    ab = np.empty(2)
    pq = np.empty(2)
    counts = np.zeros(3, dtype=np.int64)
    heap = [(0.0, n + k) for k in range(n_starts)]
    while len(heap) > 0:
        d, r = heapq.heappop(heap)
        if done[r] or d > g[r]:
            continue
        done[r] = True
        counts[0] += 1
        rx, ry = xy[r, 0], xy[r, 1]
        if r >= n:
            fan = start_cells[start_ptr[r - n] : start_ptr[r - n + 1]]
        else:
            fan = fan_cells[fan_ptr[r] : fan_ptr[r + 1]]
        for cell in fan:
            for k in range(reflex_ptr[cell], reflex_ptr[cell + 1]):
                v = reflex_ids[k]
                if v != r:
                    _relax(v, r, d, xy, g, parent, done, heap)
        sp = 0
        for cell in fan:
            for k in range(edge_ptr[cell], edge_ptr[cell + 1]):
                other = edge_other[k]
                inside = False
                for f in fan:
                    if f == other:
                        inside = True
                if inside:
                    continue
                if sp == len(st_i):
                    st_i, st_f = _grow(st_i, st_f)
                st_i[sp, 0], st_i[sp, 1] = edge_cut[k], other
                st_f[sp, 0], st_f[sp, 1], st_f[sp, 2], st_f[sp, 3] = 0.0, 1.0, 0.0, 1.0
                sp += 1
        while sp > 0:
            sp -= 1
            c, cell = st_i[sp, 0], st_i[sp, 1]
            lo, hi, plo, phi = st_f[sp, 0], st_f[sp, 1], st_f[sp, 2], st_f[sp, 3]
            counts[1] += 1
            line = lines[c]
            if len(won) < 3 * count[c] + 4:
                won = np.empty((3 * count[c] + 4, 2))
            nwon = improve(pt, proot, start, count, c, line, lo, hi, r, xy, g, won)
            if nwon == 0:
                continue
            counts[2] += 1
            pt, proot, used = replace(pt, proot, start, count, used, c, r, won, nwon)
            for w in range(nwon):
                u0, u1 = won[w, 0], won[w, 1]
                w0, w1 = max(plo, u0 - margin), min(phi, u1 + margin)
                # exact and widened cone edges (points on the cutline, relative to the root)
                ex0 = line[0] + u0 * line[2] - rx
                ey0 = line[1] + u0 * line[3] - ry
                ex1 = line[0] + u1 * line[2] - rx
                ey1 = line[1] + u1 * line[3] - ry
                px0 = line[0] + w0 * line[2] - rx
                py0 = line[1] + w0 * line[3] - ry
                px1 = line[0] + w1 * line[2] - rx
                py1 = line[1] + w1 * line[3] - ry
                width = px0 * py1 - py0 * px1
                scale = math.hypot(px0, py0) * math.hypot(px1, py1)
                if abs(width) <= min_width * scale:
                    continue
                sg = 1.0 if width > 0 else -1.0
                tol = 1e-12 * scale
                for k in range(reflex_ptr[cell], reflex_ptr[cell + 1]):
                    v = reflex_ids[k]
                    vx, vy = xy[v, 0] - rx, xy[v, 1] - ry
                    if sg * (px0 * vy - py0 * vx) >= -tol and sg * (vx * py1 - vy * px1) >= -tol:
                        _relax(v, r, d, xy, g, parent, done, heap)
                for k in range(edge_ptr[cell], edge_ptr[cell + 1]):
                    c2 = edge_cut[k]
                    if c2 == c:
                        continue
                    l2 = lines[c2]
                    if not _clip(l2, rx, ry, ex0, ey0, ex1, ey1, sg, ab):
                        continue
                    if not _clip(l2, rx, ry, px0, py0, px1, py1, sg, pq):
                        pq[0], pq[1] = ab[0], ab[1]
                    if sp == len(st_i):
                        st_i, st_f = _grow(st_i, st_f)
                    st_i[sp, 0], st_i[sp, 1] = c2, edge_other[k]
                    st_f[sp, 0], st_f[sp, 1], st_f[sp, 2], st_f[sp, 3] = ab[0], ab[1], pq[0], pq[1]
                    sp += 1
    total = count.sum()
    piece_ptr = np.zeros(n_cut + 1, dtype=np.int64)
    piece_t = np.empty((total, 2))
    piece_root = np.empty(total, dtype=np.int64)
    o = 0
    for c in range(n_cut):
        s = start[c]
        for k in range(s, s + count[c]):
            piece_t[o, 0], piece_t[o, 1], piece_root[o] = pt[k, 0], pt[k, 1], proot[k]
            o += 1
        piece_ptr[c + 1] = o
    return g, parent, piece_ptr, piece_t, piece_root, counts


@njit(cache=True)
def _grow(st_i, st_f):
    n = len(st_i)
    i2 = np.empty((2 * n, 2), dtype=np.int64)
    f2 = np.empty((2 * n, 4))
    i2[:n] = st_i
    f2[:n] = st_f
    return i2, f2
