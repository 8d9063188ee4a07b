"""Brute-force Euclidean shortest paths in polygonal free space, independent of ``cdt_cli``.

The oracle is a visibility graph over the free space's reflex vertices plus start and goal,
searched with Dijkstra. It is slow on purpose and simple enough to trust:

- A segment is *valid* iff it lies in the closed free space (it meets the interior of no
  obstacle piece: GEOS ``intersects`` and not ``touches``, exact predicates) and no *pinch
  point* lies in its relative interior. A pinch point is where the free space touches itself
  at a single point (two holes, a hole and the shell, or two components meeting at a vertex);
  passing through it is forbidden (see design.md section 1).
- Every *wedge* of free space at a pinch point is its own graph node, and a segment may end
  at that node only in a direction inside the (closed) wedge, so a path can bend at a pinch
  point but never cross from one wedge into another. A start or goal exactly at a pinch
  point belongs to every wedge there (it is free), so lengths do not obey the triangle
  inequality through such a point: s -> pinch -> g may join two wedges, which no path can.
- Starts and goals on vertices and edges need no special case: a segment may touch and run
  along the boundary (only an obstacle piece's interior or a pinch blocks it), and the start
  and goal ends carry no wedge or tangency condition.
- Edges between reflex vertices are pruned by a *closed* tangency test (both ring neighbours
  of a vertex on the same side of the edge's line, or on it), which keeps paths that run
  straight through collinear reflex vertices; ``prune=False`` turns the pruning off so tests
  can check it loses nothing.
- Speed: a coarse raster of cells surely deep inside obstacles rejects most blocked segments
  in compiled code first (it never rejects a valid one); large obstacle pieces are cut into
  tiles for the exact test. About 2,000-3,500 reflex vertices take 5-40 s.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from shapely import Polygon

Point2 = Sequence[float]
_SIN_TOL = 1e-12  # |sin| below this counts as collinear (keeps an edge when unsure)
_ANGLE_TOL = 1e-12
_PIECE_VERTICES = 200  # obstacle pieces above this size are cut into tiles
_RASTER = 1024  # cells along the longer side of the rejection raster


@dataclass
class _Wedge:
    """A sector of free space at a pinch point, counter-clockwise from ``start`` by ``span``."""

    xy: tuple[float, float]
    start: float
    span: float
    poly: int


@dataclass
class _Space:
    """Free-space polygons prepared for visibility queries."""

    polys: list[Polygon]
    # plain reflex vertices (not pinch points)
    rxy: np.ndarray  # (N, 2)
    rprev: np.ndarray  # (N, 2)
    rnext: np.ndarray  # (N, 2)
    rpoly: np.ndarray  # (N,)
    wedges: list[_Wedge]
    pinch: np.ndarray  # (P, 2) unique pinch coordinates
    pinch_tree: shapely.STRtree | None
    blockers: np.ndarray  # obstacle pieces (closed polygons), small enough to test fast
    blocker_tree: shapely.STRtree
    deep: np.ndarray  # (H, W) bool raster: cell and its 8 neighbours surely obstacle interior
    origin: np.ndarray  # (2,) raster origin
    cell: float  # raster cell size


def _rings(poly: Polygon) -> list[np.ndarray]:
    """Open coordinate arrays of a polygon's rings, free space on the left of each."""
    return [np.asarray(r.coords)[:-1, :2] for r in (poly.exterior, *poly.interiors)]


def _find_pinches(rings: list[np.ndarray]) -> tuple[np.ndarray, list[list[int]]]:
    """Vertex coordinates where the boundary touches itself (two rings, or one ring twice),
    with the rings through each."""
    verts = np.concatenate(rings)
    ring_of = np.repeat(np.arange(len(rings)), [len(r) for r in rings])
    tree = shapely.STRtree([shapely.LinearRing(r) for r in rings])
    pt_idx, ring_idx = tree.query(shapely.points(verts), predicate="intersects")
    keyed = np.column_stack([ring_of, verts])
    _, inv, counts = np.unique(keyed, axis=0, return_inverse=True, return_counts=True)
    mask = counts[inv.ravel()] > 1
    mask[pt_idx[ring_idx != ring_of[pt_idx]]] = True
    if not mask.any():
        return np.zeros((0, 2)), []
    pinch, pinv = np.unique(verts[mask], axis=0, return_inverse=True)
    which = np.full(len(verts), -1)
    which[np.flatnonzero(mask)] = pinv.ravel()
    touching: list[set[int]] = [set() for _ in pinch]
    for v, r in zip(pt_idx, ring_idx, strict=True):
        if which[v] >= 0:
            touching[which[v]].add(int(r))
    return pinch, [sorted(t) for t in touching]


def _rays_at(p: np.ndarray, ring: np.ndarray) -> list[tuple[float, bool]]:
    """Boundary rays of ``ring`` leaving point ``p``: (angle, free space on its CCW side)."""
    nxt = np.roll(ring, -1, axis=0)
    hits = np.flatnonzero((ring == p).all(axis=1))
    rays = []
    for i in hits:
        for q, opens in ((nxt[i], True), (ring[i - 1], False)):
            rays.append((math.atan2(q[1] - p[1], q[0] - p[0]), opens))
    if len(hits) == 0:  # p lies inside an edge of this ring
        segs = shapely.linestrings(np.stack([ring, nxt], axis=1))
        i = int(np.argmin(shapely.distance(segs, shapely.Point(p))))
        a, b = ring[i], nxt[i]
        rays.append((math.atan2(b[1] - p[1], b[0] - p[0]), True))
        rays.append((math.atan2(a[1] - p[1], a[0] - p[0]), False))
    return rays


def _wedges_at(
    p: np.ndarray, rings: list[np.ndarray], ring_poly: list[int], through: list[int]
) -> list[_Wedge]:
    """Free sectors at pinch point ``p``: from each opening ray to the next ray CCW."""
    rays = [(a, o, ring_poly[r]) for r in through for a, o in _rays_at(p, rings[r])]
    rays.sort(key=lambda r: (r[0], r[1]))
    wedges = []
    for k, (angle, opens, poly) in enumerate(rays):
        if not opens:
            continue
        nxt = rays[(k + 1) % len(rays)][0]
        span = (nxt - angle) % (2 * math.pi)
        if span > _ANGLE_TOL:
            wedges.append(_Wedge((float(p[0]), float(p[1])), angle, span, poly))
    return wedges


def _cut_lines(lo: float, hi: float, n: int, avoid: np.ndarray) -> np.ndarray:
    """``n - 1`` cut positions spread over (lo, hi), each strictly between two ``avoid`` values,
    so no segment between avoided coordinates can run along a cut."""
    vals = np.unique(np.r_[avoid, lo, hi])
    want = lo + (hi - lo) * np.arange(1, n) / n
    k = np.clip(np.searchsorted(vals, want, side="right"), 1, len(vals) - 1)
    return np.unique((vals[k - 1] + vals[k]) / 2)


def _blockers(polys: list[Polygon], avoid: np.ndarray) -> np.ndarray:
    """The obstacle region (a box around everything minus free space) as small closed pieces.

    A segment lies in the closed free space iff it meets no piece's interior. Pieces with many
    vertices are cut along axis lines that avoid every vertex and query coordinate; a segment
    whose interior enters the obstacle then enters some piece's interior too.
    """
    free = shapely.union_all(polys)
    (x0, y0), (x1, y1) = avoid.min(axis=0), avoid.max(axis=0)  # vertices and queries
    pad = max(x1 - x0, y1 - y0, 1.0)
    box = shapely.box(x0 - pad, y0 - pad, x1 + pad, y1 + pad)
    pieces = []
    for piece in shapely.get_parts(shapely.difference(box, free)):
        nv = shapely.get_num_coordinates(piece)
        if nv <= _PIECE_VERTICES:
            pieces.append(piece)
            continue
        n = int(math.ceil(math.sqrt(nv / _PIECE_VERTICES)))
        bx0, by0, bx1, by1 = piece.bounds
        xs = np.r_[bx0, _cut_lines(bx0, bx1, n, avoid[:, 0]), bx1]
        ys = np.r_[by0, _cut_lines(by0, by1, n, avoid[:, 1]), by1]
        gx, gy = np.meshgrid(np.arange(len(xs) - 1), np.arange(len(ys) - 1))
        tiles = shapely.box(xs[gx.ravel()], ys[gy.ravel()], xs[gx.ravel() + 1], ys[gy.ravel() + 1])
        shapely.prepare(piece)
        parts = shapely.get_parts(shapely.intersection(piece, tiles))
        pieces.extend(p for p in parts if isinstance(p, Polygon) and p.area > 0)
    return np.array(pieces, dtype=object)


def _deep_raster(polys: list[Polygon]) -> tuple[np.ndarray, np.ndarray, float]:
    """A coarse raster whose marked cells are certainly deep inside obstacles.

    Free polygons are filled and grown by two cells, and a cell is marked only if it and its
    8 neighbours stay unfilled, so a segment walked through a marked cell (even with float
    error of a cell) truly enters an obstacle. It only ever rejects; exact tests decide the rest.
    """
    x0, y0, x1, y1 = shapely.union_all(polys).bounds
    cell = max(x1 - x0, y1 - y0, 1e-9) / _RASTER
    origin = np.array([x0 - 4 * cell, y0 - 4 * cell])
    shape = (int((y1 - y0) / cell) + 9, int((x1 - x0) / cell) + 9)
    free = np.zeros(shape, np.uint8)
    for p in polys:
        canvas = np.zeros(shape, np.uint8)
        to_px = [np.round((r - origin) / cell * 16).astype(np.int32) for r in _rings(p)]
        cv2.fillPoly(canvas, to_px[:1], 1, shift=4)
        if len(to_px) > 1:
            cv2.fillPoly(canvas, to_px[1:], 0, shift=4)
        cv2.polylines(canvas, to_px, True, 1, shift=4)
        free |= canvas
    grown = cv2.dilate(free, np.ones((5, 5), np.uint8))
    deep = cv2.erode(1 - grown, np.ones((3, 3), np.uint8), borderValue=0).astype(bool)
    return deep, origin, cell


def _walk_blocked(deep, ax, ay, bx, by, chunk: int = 1 << 22):
    """For each segment (in raster units), whether its cell walk meets a deep cell: the
    points a + (s / steps) (b - a), s = 0..steps, at two per cell, all segments at once
    (in chunks of about ``chunk`` points)."""
    h, w = deep.shape
    dx, dy = bx - ax, by - ay
    steps = (np.maximum(np.abs(dx), np.abs(dy)) * 2.0).astype(np.int64) + 1
    out = np.zeros(len(ax), np.bool_)
    ends = np.cumsum(steps + 1)
    lo = 0
    while lo < len(ax):
        hi = max(int(np.searchsorted(ends, ends[lo] - (steps[lo] + 1) + chunk, "right")), lo + 1)
        k = np.repeat(np.arange(lo, hi), steps[lo:hi] + 1)
        first = np.repeat(ends[lo:hi] - (steps[lo:hi] + 1), steps[lo:hi] + 1)
        t = (np.arange(len(k)) + (ends[lo] - (steps[lo] + 1)) - first) / steps[k]
        c = (ax[k] + t * dx[k]).astype(np.int64)
        r = (ay[k] + t * dy[k]).astype(np.int64)
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        hit = np.zeros(len(k), np.bool_)
        hit[inside] = deep[r[inside], c[inside]]
        out[k[hit]] = True
        lo = hi
    return out


def _prepare(polygons: Iterable[Polygon], queries: np.ndarray) -> _Space:
    """Orient, clean and index the free space: reflex vertices, pinch points, wedges, and the
    obstacle pieces (cut to avoid the ``queries`` coordinates too)."""
    polys = [
        shapely.orient_polygons(shapely.remove_repeated_points(p))
        for p in polygons
        if not p.is_empty
    ]
    for p in polys:
        shapely.prepare(p)
    rings, ring_poly = [], []
    for k, p in enumerate(polys):
        for r in _rings(p):
            rings.append(r)
            ring_poly.append(k)
    if not rings:
        z = np.zeros((0, 2))
        empty = np.zeros(0, dtype=object)
        tree = shapely.STRtree(empty)
        no = np.zeros((1, 1), bool)
        return _Space(polys, z, z, z, np.zeros(0, int), [], z, None, empty, tree, no, z[0], 1.0)
    pinch, through = _find_pinches(rings)
    pinch_set = {tuple(q) for q in pinch}
    rxy, rprev, rnext, rpoly = [], [], [], []
    for ring, poly in zip(rings, ring_poly, strict=True):
        prev, nxt = np.roll(ring, 1, axis=0), np.roll(ring, -1, axis=0)
        a, b = ring - prev, nxt - ring
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        keep = cross < 0
        if pinch_set:
            keep &= np.array([tuple(q) not in pinch_set for q in ring])
        rxy.append(ring[keep])
        rprev.append(prev[keep])
        rnext.append(nxt[keep])
        rpoly.append(np.full(int(keep.sum()), poly))
    wedges = [
        w for q, t in zip(pinch, through, strict=True) for w in _wedges_at(q, rings, ring_poly, t)
    ]
    tree = shapely.STRtree(shapely.points(pinch)) if len(pinch) else None
    blockers = _blockers(polys, np.vstack([*rings, queries.reshape(-1, 2)]))
    deep, origin, cell = _deep_raster(polys)
    return _Space(
        polys,
        np.concatenate(rxy),
        np.concatenate(rprev),
        np.concatenate(rnext),
        np.concatenate(rpoly),
        wedges,
        pinch,
        tree,
        blockers,
        shapely.STRtree(blockers),
        deep,
        origin,
        cell,
    )


def _side(d: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Sign of cross(d, e) with a relative dead band (0 = collinear or unsure)."""
    cross = d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]
    scale = np.hypot(d[:, 0], d[:, 1]) * np.hypot(e[:, 0], e[:, 1])
    return np.where(np.abs(cross) <= _SIN_TOL * scale, 0, np.sign(cross))


def _in_wedge(angle: np.ndarray, start: np.ndarray, span: np.ndarray) -> np.ndarray:
    """Whether direction ``angle`` lies in the closed CCW sector [start, start + span]."""
    rel = (angle - start) % (2 * math.pi)
    return (rel <= span + _ANGLE_TOL) | (rel >= 2 * math.pi - _ANGLE_TOL)


def _no_pinch_inside(space: _Space, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For segments a[i]->b[i]: True where no pinch point lies in the relative interior."""
    ok = np.ones(len(a), bool)
    if space.pinch_tree is None or len(a) == 0:
        return ok
    seg_idx, pt_idx = space.pinch_tree.query(
        shapely.linestrings(np.stack([a, b], axis=1)), predicate="intersects"
    )
    q = space.pinch[pt_idx]
    inside = ~((q == a[seg_idx]).all(axis=1) | (q == b[seg_idx]).all(axis=1))
    ok[seg_idx[inside]] = False
    return ok


@dataclass
class _Nodes:
    """Graph nodes of one polygon: plain reflex vertices then pinch wedges."""

    xy: np.ndarray  # (n, 2)
    prev: np.ndarray  # (n, 2), only meaningful where is_reflex
    next: np.ndarray
    is_reflex: np.ndarray  # (n,) bool; False for wedge nodes
    wstart: np.ndarray  # (n,) wedge start angle (wedge nodes)
    wspan: np.ndarray  # (n,) wedge span; 2*pi for reflex nodes (no constraint)


def _nodes(space: _Space, poly: int) -> _Nodes:
    m = space.rpoly == poly
    ws = [w for w in space.wedges if w.poly == poly]
    nr, nw = int(m.sum()), len(ws)
    wxy = np.array([w.xy for w in ws]).reshape(nw, 2)
    return _Nodes(
        xy=np.vstack([space.rxy[m], wxy]),
        prev=np.vstack([space.rprev[m], wxy]),
        next=np.vstack([space.rnext[m], wxy]),
        is_reflex=np.r_[np.ones(nr, bool), np.zeros(nw, bool)],
        wstart=np.r_[np.zeros(nr), [w.start for w in ws]],
        wspan=np.r_[np.full(nr, 2 * math.pi), [w.span for w in ws]],
    )


def _end_ok(nodes: _Nodes, i: np.ndarray, other: np.ndarray, prune: bool) -> np.ndarray:
    """Node-end conditions for segments node i -> other: wedge direction and tangency."""
    d = other - nodes.xy[i]
    ok = (d != 0).any(axis=1)
    ok &= _in_wedge(np.arctan2(d[:, 1], d[:, 0]), nodes.wstart[i], nodes.wspan[i])
    if prune:
        s1 = _side(d, nodes.prev[i] - nodes.xy[i])
        s2 = _side(d, nodes.next[i] - nodes.xy[i])
        ok &= ~nodes.is_reflex[i] | (s1 * s2 >= 0)
    return ok


def _in_free(space: _Space, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For segments a[i]->b[i]: True where the segment meets no obstacle piece's interior."""
    ra, rb = (a - space.origin) / space.cell, (b - space.origin) / space.cell
    ok = ~_walk_blocked(space.deep, ra[:, 0], ra[:, 1], rb[:, 0], rb[:, 1])
    idx = np.flatnonzero(ok)
    a, b = a[idx], b[idx]
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    seg_idx, piece_idx = space.blocker_tree.query(lines, predicate="intersects")
    enters = ~shapely.touches(space.blockers[piece_idx], lines[seg_idx])
    ok[idx[seg_idx[enters]]] = False
    return ok


def _valid(space: _Space, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segments a[i]->b[i] lying in the closed free space and through no pinch point."""
    if len(a) == 0:
        return np.zeros(0, bool)
    ok = _in_free(space, a, b)
    idx = np.flatnonzero(ok)
    ok[idx] = _no_pinch_inside(space, a[idx], b[idx])
    return ok


def _point_edges(
    space: _Space, nodes: _Nodes, p: np.ndarray, prune: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Nodes visible from point p (usable as path edges) and their distances."""
    i = np.arange(len(nodes.xy))
    pp = np.broadcast_to(p, nodes.xy.shape)
    i = i[_end_ok(nodes, i, pp[i], prune)]
    i = i[_valid(space, nodes.xy[i], pp[i])]
    return i, np.hypot(*(nodes.xy[i] - p).T)


def _graph(space: _Space, nodes: _Nodes, s: np.ndarray, prune: bool) -> csr_matrix:
    """Visibility graph of the polygon's nodes plus the start as node ``n``."""
    n = len(nodes.xy)
    i, j = np.triu_indices(n, 1)
    keep = _end_ok(nodes, i, nodes.xy[j], prune) & _end_ok(nodes, j, nodes.xy[i], prune)
    i, j = i[keep], j[keep]
    keep = _valid(space, nodes.xy[i], nodes.xy[j])
    i, j = i[keep], j[keep]
    w = np.hypot(*(nodes.xy[i] - nodes.xy[j]).T)
    si, sd = _point_edges(space, nodes, s, prune)
    rows, cols = np.r_[i, si], np.r_[j, np.full(len(si), n)]
    return csr_matrix((np.r_[w, sd], (rows, cols)), shape=(n + 1, n + 1))


def _solve(
    space: _Space, start: Point2, goals: np.ndarray, prune: bool
) -> tuple[np.ndarray, list[list[tuple[float, float]] | None]]:
    """Lengths and paths from start to every goal, over each polygon holding the start."""
    s = np.asarray(start, float)
    best = np.full(len(goals), np.inf)
    paths: list[list[tuple[float, float]] | None] = [None] * len(goals)
    sp = shapely.Point(s)
    for poly in range(len(space.polys)):
        if not shapely.covers(space.polys[poly], sp):
            continue
        nodes = _nodes(space, poly)
        n = len(nodes.xy)
        g = _graph(space, nodes, s, prune)
        dist, pred = dijkstra(g, directed=False, indices=n, return_predecessors=True)
        for k, goal in enumerate(goals):
            if not shapely.covers(space.polys[poly], shapely.Point(goal)):
                continue
            cand, last = np.inf, -1
            if bool(_valid(space, s[None], goal[None])[0]) or (goal == s).all():
                cand = float(np.hypot(*(goal - s)))
            gi, gd = _point_edges(space, nodes, goal, prune)
            if len(gi):
                tot = dist[gi] + gd
                j = int(np.argmin(tot))
                if tot[j] < cand:
                    cand, last = float(tot[j]), int(gi[j])
            if cand < best[k]:
                best[k] = cand
                chain = []
                while last >= 0 and last != n:
                    chain.append(tuple(map(float, nodes.xy[last])))
                    last = int(pred[last])
                pts = [tuple(map(float, s)), *reversed(chain), tuple(map(float, goal))]
                paths[k] = pts
    return best, paths


def shortest_lengths(
    polygons: list[Polygon], start: Point2, goals: Sequence[Point2], prune: bool = True
) -> np.ndarray:
    """Shortest free-space path length from ``start`` to each goal (inf if none).

    A start or goal outside every closed free polygon has no path (inf). One visibility graph
    serves all goals.
    """
    g = np.asarray(goals, float).reshape(-1, 2)
    space = _prepare(polygons, np.vstack([np.asarray(start, float), g]))
    return _solve(space, start, g, prune)[0]


def shortest_length(polygons: list[Polygon], start: Point2, goal: Point2) -> float:
    """Shortest free-space path length from ``start`` to ``goal`` (inf if none)."""
    return float(shortest_lengths(polygons, start, [goal])[0])


def shortest_path(
    polygons: list[Polygon], start: Point2, goal: Point2
) -> tuple[float, list[tuple[float, float]] | None]:
    """Shortest length and one optimal polyline (start ... goal), or (inf, None)."""
    g = np.asarray([goal], float)
    lengths, paths = _solve(_prepare(polygons, np.vstack([start, g])), start, g, True)
    return float(lengths[0]), paths[0]


def path_length(path: Sequence[Point2]) -> float:
    """Euclidean length of a polyline."""
    p = np.asarray(path, float).reshape(-1, 2)
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def path_is_valid(polygons: list[Polygon], path: Sequence[Point2]) -> bool:
    """Whether a polyline stays in the closed free space and never crosses a pinch point.

    Each segment must lie in the free space and have no pinch point in its relative interior;
    a path vertex at a pinch point must arrive and leave through the same wedge.
    """
    if path is None or len(path) == 0:
        return False
    p = np.asarray(path, float).reshape(-1, 2)
    p = p[np.r_[True, (np.diff(p, axis=0) != 0).any(axis=1)]]
    space = _prepare(polygons, p)
    if len(p) == 1:
        return any(shapely.covers(q, shapely.Point(p[0])) for q in space.polys)
    if not _valid(space, p[:-1], p[1:]).all():
        return False
    for k in range(1, len(p) - 1):
        here = [w for w in space.wedges if w.xy == (p[k, 0], p[k, 1])]
        if not here:
            continue
        d_in, d_out = p[k - 1] - p[k], p[k + 1] - p[k]
        angles = np.array([math.atan2(d_in[1], d_in[0]), math.atan2(d_out[1], d_out[0])])
        if not any(_in_wedge(angles, np.array(w.start), np.array(w.span)).all() for w in here):
            return False
    return True


def pixel_polygons(occupied: np.ndarray) -> list[Polygon]:
    """Pixel-exact free space of a boolean grid (True = blocked): union of free pixel squares.

    Pixel (r, c) is the square [c, c+1] x [r, r+1] (pixel frame). Runs of free pixels in each
    row become boxes, so the union stays cheap on small maps.
    """
    free = ~np.asarray(occupied, bool)
    padded = np.pad(free, ((0, 0), (1, 1))).astype(np.int8)
    rows, cols = np.nonzero(np.diff(padded, axis=1))
    starts, ends = cols[0::2], cols[1::2]
    boxes = shapely.box(starts, rows[0::2], ends, rows[0::2] + 1)
    merged = shapely.union_all(boxes)
    return [g for g in shapely.get_parts(merged) if isinstance(g, Polygon) and g.area > 0]
