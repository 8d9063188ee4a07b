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

from .envelope import Line, improve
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
    """Per-cell geometry of a topology in plain Python lists, for the scalar propagation loop."""

    edges: list[list[tuple[int, int]]]  # cell -> [(cutline, other cell)]
    reflex: list[list[int]]  # cell -> reflex corner ids
    fan_ptr: np.ndarray  # corner -> cells CSR
    fan_cells: np.ndarray
    lines: list[Line]  # cutline -> geometry
    corner_xy: list[tuple[float, float]]

    @classmethod
    def build(cls, topo: Topology) -> CellGraph:
        corners = topo.corners
        counts = np.diff(topo.cell_ptr)
        cut = topo.cell_edge_cutline.tolist()
        cc = topo.cell_corners.tolist()
        cut_cells = topo.cutline_cells.tolist()
        reflex_flag = topo.corner_reflex.tolist()
        edges: list[list[tuple[int, int]]] = []
        reflex: list[list[int]] = []
        ptr = topo.cell_ptr.tolist()
        for i in range(topo.n_cells):
            es = []
            rf = []
            for k in range(ptr[i], ptr[i + 1]):
                v = cc[k]
                if reflex_flag[v]:
                    rf.append(v)
                c = cut[k]
                if c >= 0:
                    a, b = cut_cells[c]
                    other = b if a == i else a
                    es.append((c, other))
            edges.append(es)
            reflex.append(rf)
        cell_of = np.repeat(np.arange(topo.n_cells), counts)
        order = np.argsort(topo.cell_corners, kind="stable")
        fan_ptr = np.zeros(len(corners) + 1, dtype=np.int64)
        np.add.at(fan_ptr, topo.cell_corners + 1, 1)
        a = corners[topo.cutlines[:, 0]]
        b = corners[topo.cutlines[:, 1]]
        lines = [Line(*ab) for ab in np.hstack([a, b]).tolist()]
        return cls(
            edges=edges,
            reflex=reflex,
            fan_ptr=np.cumsum(fan_ptr),
            fan_cells=cell_of[order],
            lines=lines,
            corner_xy=[tuple(p) for p in corners.tolist()],
        )

    def fan(self, corner: int) -> list[int]:
        return self.fan_cells[self.fan_ptr[corner] : self.fan_ptr[corner + 1]].tolist()


@dataclass
class EncodingSets:
    """SetInit's result: root distances and parents, and every cutline's envelope."""

    start: tuple[float, float]
    start_cells: list[int]
    g: np.ndarray  # (V + 1,) root distances (inf: not a root or unreached); g[V] is the start
    parent: np.ndarray  # (V + 1,) parent root, -1 for the start and for unreached
    envelopes: list[list[list]]  # cutline -> [[t0, t1, root], ...]
    stats: dict = field(default_factory=dict)


def set_init(
    topo: Topology, graph: CellGraph, locator: Locator, start: tuple[float, float]
) -> EncodingSets:
    """Run SetInit from ``start`` (a free point of the map, in the map's frame)."""
    sx, sy = float(start[0]), float(start[1])
    if not (math.isfinite(sx) and math.isfinite(sy)):
        raise CdtError(f"start ({start[0]}, {start[1]}) is not a finite point")
    start_cells = locator.cells_at((sx, sy))
    if not start_cells:
        raise CdtError(f"start ({sx:g}, {sy:g}) is not in free space")
    n = len(graph.corner_xy)
    s = n  # the start's root id
    g = [math.inf] * (n + 1)
    parent = [-1] * (n + 1)
    g[s] = 0.0
    xy = [*graph.corner_xy, (sx, sy)]
    roots: list[tuple[float, float, float]] = [(x, y, math.inf) for x, y in xy]
    roots[s] = (sx, sy, 0.0)
    envelopes: list[list[list]] = [[] for _ in graph.lines]
    stats = {"roots_settled": 0, "windows": 0, "envelope_updates": 0, "rewirings": 0}
    done = [False] * (n + 1)
    heap: list[tuple[float, int]] = [(0.0, s)]

    def relax(v: int, rx: float, ry: float, gr: float, r: int) -> None:
        vx, vy = xy[v]
        d = gr + math.hypot(vx - rx, vy - ry)
        if d < g[v] and not done[v]:
            g[v] = d
            parent[v] = r
            heapq.heappush(heap, (d, v))

    def window(
        r: int,
        rx: float,
        ry: float,
        gr: float,
        c: int,
        cell: int,
        lo: float,
        hi: float,
        plo: float,
        phi: float,
    ) -> None:
        """Root r sees [lo, hi] of cutline c (propagate over [plo, phi]) and enters ``cell``."""
        stats["windows"] += 1
        line = graph.lines[c]
        won = improve(envelopes[c], line, lo, hi, r, roots[r], roots)
        if not won:
            return
        stats["envelope_updates"] += 1
        for u0, u1 in won:
            w0 = max(plo, u0 - MARGIN)
            w1 = min(phi, u1 + MARGIN)
            enter(r, rx, ry, gr, c, cell, u0, u1, w0, w1)

    def enter(
        r: int,
        rx: float,
        ry: float,
        gr: float,
        c: int,
        cell: int,
        lo: float,
        hi: float,
        plo: float,
        phi: float,
    ) -> None:
        line = graph.lines[c]
        # exact and widened cone edges (points on the cutline)
        ex0, ey0 = line.ax + lo * line.dx - rx, line.ay + lo * line.dy - ry
        ex1, ey1 = line.ax + hi * line.dx - rx, line.ay + hi * line.dy - ry
        px0, py0 = line.ax + plo * line.dx - rx, line.ay + plo * line.dy - ry
        px1, py1 = line.ax + phi * line.dx - rx, line.ay + phi * line.dy - ry
        width = px0 * py1 - py0 * px1
        scale = math.hypot(px0, py0) * math.hypot(px1, py1)
        if abs(width) <= MIN_WIDTH * scale:
            return
        sg = 1.0 if width > 0 else -1.0
        tol = 1e-12 * scale
        for v in graph.reflex[cell]:
            vx, vy = xy[v][0] - rx, xy[v][1] - ry
            if sg * (px0 * vy - py0 * vx) >= -tol and sg * (vx * py1 - vy * px1) >= -tol:
                relax(v, rx, ry, gr, r)
        for c2, other in graph.edges[cell]:
            if c2 == c:
                continue
            l2 = graph.lines[c2]
            a = _clip(l2, rx, ry, ex0, ey0, ex1, ey1, sg)
            if a is None:
                continue
            b = _clip(l2, rx, ry, px0, py0, px1, py1, sg)
            window(r, rx, ry, gr, c2, other, a[0], a[1], b[0], b[1])

    while heap:
        d, r = heapq.heappop(heap)
        if done[r] or d > g[r]:
            continue
        done[r] = True
        stats["roots_settled"] += 1
        rx, ry = xy[r]
        roots[r] = (rx, ry, d)
        fan = start_cells if r == s else graph.fan(r)
        fan_set = set(fan)
        for cell in fan:
            for v in graph.reflex[cell]:
                if v != r:
                    relax(v, rx, ry, d, r)
        for cell in fan:
            for c, other in graph.edges[cell]:
                if other in fan_set:
                    continue
                window(r, rx, ry, d, c, other, 0.0, 1.0, 0.0, 1.0)

    stats["pieces"] = sum(len(e) for e in envelopes)
    stats["encodings"] = len({p[2] for e in envelopes for p in e})
    return EncodingSets(
        start=(sx, sy),
        start_cells=start_cells,
        g=np.asarray(g, dtype=np.float64),
        parent=np.asarray(parent, dtype=np.int32),
        envelopes=envelopes,
        stats=stats,
    )


def _clip(
    line: Line, rx: float, ry: float, e0x: float, e0y: float, e1x: float, e1y: float, sg: float
) -> tuple[float, float] | None:
    """Part [u0, u1] of cutline ``line`` inside the cone from (rx, ry) between rays e0 and e1."""
    u0, u1 = 0.0, 1.0
    # f(u) = sg * cross(e0, X(u) - R) >= 0 and sg * cross(X(u) - R, e1) >= 0, linear in u
    qx, qy = line.ax - rx, line.ay - ry
    for f0, f1 in (
        (sg * (e0x * qy - e0y * qx), sg * (e0x * (qy + line.dy) - e0y * (qx + line.dx))),
        (sg * (qx * e1y - qy * e1x), sg * ((qx + line.dx) * e1y - (qy + line.dy) * e1x)),
    ):
        if f0 < 0.0 and f1 < 0.0:
            return None
        if f0 < 0.0:
            u0 = max(u0, f0 / (f0 - f1))
        elif f1 < 0.0:
            u1 = min(u1, f0 / (f0 - f1))
    if u1 <= u0:
        return None
    return u0, u1
