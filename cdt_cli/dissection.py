"""Convex dissection of the free space into cells joined by cutlines (no Steiner points).

Two methods build the same :class:`~cdt_cli.topology.Topology`:

- ``"hm"``: a constrained Delaunay triangulation merged by Hertel-Mehlhorn (drop a diagonal
  when both of its ends stay convex; longest diagonals first).
- ``"authors"``: from every reflex corner cut to the nearest visible vertex strictly inside the
  reflex angle, re-queue any angle still above 180 degrees, then trace the faces.

Corners are the vertices of the free-space boundary traced wedge by wedge: where free space
touches itself at a point (a pinch), the boundary walk turns into the neighbouring ring, so a
pinch point gets one corner per wedge and holes that touch each other (or the exterior) become
one ring. Every cell and cutline uses the corner copy on its own side, so no path can pass
through a pinch. Angles of exactly 180 degrees may occur in cells (never in the free space).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
import shapely
from numba import njit

from cdt_cli.errors import CdtError
from cdt_cli.topology import Topology

METHODS = ("hm", "authors")
DEFAULT_METHOD = "hm"
_COLLINEAR_RTOL = 1e-12


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of (a - o) x (b - o), row-wise."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def _turn(prev: np.ndarray, cur: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Sign of the turn prev -> cur -> nxt: +1 left, -1 right, 0 collinear (relative tolerance).

    The tolerance absorbs the rounding of world coordinates such as -10.05 + k * 0.05; pixel
    coordinates are exact anyway.
    """
    a = cur - prev
    b = nxt - cur
    z = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    tol = _COLLINEAR_RTOL * np.hypot(a[:, 0], a[:, 1]) * np.hypot(b[:, 0], b[:, 1])
    return np.where(z > tol, 1, np.where(z < -tol, -1, 0))


def _clean_ring(xy: np.ndarray) -> np.ndarray:
    """Open ring without repeated or collinear vertices (free space on the left is done later)."""
    xy = xy[:-1] if len(xy) > 1 and np.array_equal(xy[0], xy[-1]) else xy
    xy = xy[np.any(xy != np.roll(xy, 1, axis=0), axis=1)]
    if len(xy) < 3:
        return xy
    return xy[_turn(np.roll(xy, 1, axis=0), xy, np.roll(xy, -1, axis=0)) != 0]


def _node_rings(rings: list[np.ndarray]) -> list[np.ndarray]:
    """Insert every ring vertex that touches the interior of another ring's edge into that edge.

    A hole may touch the shell (or another hole) at one of its vertices lying on the other's
    edge; after noding every touch point is a vertex of every ring through it, so the boundary
    can be traced wedge by wedge. GEOS decides the touch with the same robust predicate that
    made the polygon valid.
    """
    if len(rings) < 2:
        return rings
    starts = np.cumsum([0] + [len(r) for r in rings])
    pts = np.concatenate(rings)
    ends = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
    segs = shapely.linestrings(np.stack([pts, ends], axis=1))
    tree = shapely.STRtree(shapely.points(pts))
    seg_i, pt_i = tree.query(segs, predicate="intersects")
    on_end = np.all(pts[pt_i] == pts[seg_i], axis=1) | np.all(pts[pt_i] == ends[seg_i], axis=1)
    seg_i, pt_i = seg_i[~on_end], pt_i[~on_end]
    if len(seg_i) == 0:
        return rings
    ring_of_seg = np.searchsorted(starts, seg_i, side="right") - 1
    out = []
    for j, ring in enumerate(rings):
        mine = ring_of_seg == j
        if not mine.any():
            out.append(ring)
            continue
        s, p = seg_i[mine], pts[pt_i[mine]]
        a, b = pts[s], ends[s]
        t = np.einsum("ij,ij->i", p - a, b - a) / np.einsum("ij,ij->i", b - a, b - a)
        local = s - starts[j]
        # Original vertex k sorts at key 2k, a point inserted on edge k at 2k + t (0 < t < 1).
        keys = np.concatenate([2.0 * np.arange(len(ring)), 2.0 * local + t])
        merged = np.concatenate([ring, p])[np.argsort(keys, kind="stable")]
        out.append(merged[np.any(merged != np.roll(merged, 1, axis=0), axis=1)])
    return out


@njit(cache=True)
def _cycles(succ: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Decompose a permutation into cycles: (order, cycle starts) in CSR form."""
    n = len(succ)
    seen = np.zeros(n, np.bool_)
    order = np.empty(n, np.int64)
    ptr = [0]
    k = 0
    for s in range(n):
        if seen[s]:
            continue
        e = s
        while not seen[e]:
            seen[e] = True
            order[k] = e
            k += 1
            e = succ[e]
        ptr.append(k)
    return order, np.array(ptr, np.int64)


def _coord_ids(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ids, unique coordinates): equal coordinates share an id (exact comparison)."""
    key = np.ascontiguousarray(xy, dtype=np.float64).view(np.complex128).ravel()
    uniq, inv = np.unique(key, return_inverse=True)
    return inv.ravel(), np.stack([uniq.real, uniq.imag], axis=1)




def _trace_boundary(rings: list[np.ndarray]) -> list[np.ndarray]:
    """Re-trace oriented rings (free space on the left) so that each vertex visit is one wedge.

    Edge ``i`` runs from vertex occurrence ``i`` to the next one of its ring. At a point with
    several outgoing edges the walk leaves by the first edge clockwise from the way it came in,
    which keeps free space on the left and turns into the touching ring.
    """
    pts = np.concatenate(rings)
    starts = np.cumsum([0] + [len(r) for r in rings])
    nxt = np.concatenate(
        [np.roll(np.arange(a, b), -1) for a, b in zip(starts[:-1], starts[1:], strict=True)]
    )
    vid, _ = _coord_ids(pts)
    outdeg = np.bincount(vid)
    if outdeg.max() == 1:
        return rings
    succ = nxt.copy()
    for v in np.flatnonzero(outdeg > 1):
        outs = np.flatnonzero(vid == v)
        out_dir = pts[nxt[outs]] - pts[outs]
        out_ang = np.arctan2(out_dir[:, 1], out_dir[:, 0])
        for e in np.flatnonzero(vid[nxt] == v):
            back = pts[e] - pts[nxt[e]]
            cw = np.mod(np.arctan2(back[1], back[0]) - out_ang, 2 * np.pi)
            cw[cw == 0] = 2 * np.pi
            succ[e] = outs[np.argmin(cw)]
    order, ptr = _cycles(succ)
    return [pts[order[a:b]] for a, b in zip(ptr[:-1], ptr[1:], strict=True)]


def _signed_area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


@dataclass
class _Boundary:
    """Free-space boundary as wedge corners, plus the cleaned polygons to triangulate."""

    corners: np.ndarray  # (V, 2)
    nxt: np.ndarray  # (V,) next corner along its ring (free space on the left)
    prv: np.ndarray  # (V,)
    reflex: np.ndarray  # (V,) bool
    corner_component: np.ndarray  # (V,)
    ring_ptr: np.ndarray
    ring_component: np.ndarray
    ring_is_hole: np.ndarray
    component_holes: np.ndarray
    polygons: list[shapely.Polygon]


def _prepare(polygons: list[shapely.Polygon]) -> _Boundary:
    """Orient, clean (no repeated or collinear vertices), node and trace every component."""
    rings_out: list[np.ndarray] = []
    ring_component: list[int] = []
    ring_is_hole: list[bool] = []
    holes_per_comp: list[int] = []
    cleaned: list[shapely.Polygon] = []
    for k, poly in enumerate(polygons):
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            raise CdtError(f"free-space component {k} is not a non-empty polygon")
        if not poly.is_valid:
            raise CdtError(f"free-space component {k} is invalid: {shapely.is_valid_reason(poly)}")
        rings = [_clean_ring(np.asarray(r.coords, dtype=np.float64)) for r in
                 (poly.exterior, *poly.interiors)]
        if len(rings[0]) < 3:
            raise CdtError(f"free-space component {k} has no area")
        rings = [rings[0]] + [r for r in rings[1:] if len(r) >= 3]
        # Free space on the left: exterior counter-clockwise, holes clockwise.
        rings = [r if (_signed_area(r) > 0) == (i == 0) else r[::-1] for i, r in enumerate(rings)]
        rings = _node_rings(rings)
        cleaned.append(shapely.Polygon(rings[0], rings[1:]))
        traced = _trace_boundary(rings)
        areas = np.array([_signed_area(r) for r in traced])
        order = np.argsort(-areas, kind="stable")  # the exterior (only positive ring) first
        if not (areas[order[0]] > 0 and (len(order) == 1 or areas[order[1]] < 0)):
            raise CdtError(f"free-space component {k}: boundary does not trace to one exterior")
        rings_out.extend(traced[i] for i in order)
        ring_component.extend([k] * len(traced))
        ring_is_hole.extend([False] + [True] * (len(traced) - 1))
        holes_per_comp.append(len(traced) - 1)
    if not rings_out:
        raise CdtError("no free space to dissect")
    sizes = np.array([len(r) for r in rings_out])
    ring_ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    corners = np.concatenate(rings_out)
    idx = np.arange(len(corners))
    local = idx - np.repeat(ring_ptr[:-1], sizes)
    base = np.repeat(ring_ptr[:-1], sizes)
    size = np.repeat(sizes, sizes)
    nxt = base + (local + 1) % size
    prv = base + (local - 1) % size
    # A wedge of exactly 180 degrees can only remain at a pinch point; it is not reflex.
    reflex = _turn(corners[prv], corners, corners[nxt]) < 0
    return _Boundary(
        corners=corners,
        nxt=nxt,
        prv=prv,
        reflex=reflex,
        corner_component=np.repeat(np.array(ring_component), sizes),
        ring_ptr=ring_ptr,
        ring_component=np.array(ring_component, dtype=np.int32),
        ring_is_hole=np.array(ring_is_hole, dtype=bool),
        component_holes=np.array(holes_per_comp, dtype=np.int32),
        polygons=cleaned,
    )


def _in_wedge(b: _Boundary, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether direction ``d`` leaves corner ``c`` strictly into its free-space wedge."""
    p = b.corners[c]
    e1 = b.corners[b.nxt[c]] - p
    e2 = b.corners[b.prv[c]] - p
    s1 = e1[:, 0] * d[:, 1] - e1[:, 1] * d[:, 0] > 0
    s2 = d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0] > 0
    return np.where(b.reflex[c], s1 | s2, s1 & s2)


def _locate_corners(b: _Boundary, pts: np.ndarray, inward: np.ndarray) -> np.ndarray:
    """Corner id of each point in ``pts``; at a pinch, the copy whose wedge holds ``inward``."""
    n = len(b.corners)
    gid, _ = _coord_ids(np.concatenate([b.corners, pts]))
    cgid, pgid = gid[:n], gid[n:]
    by_group = np.argsort(cgid, kind="stable")
    count = np.bincount(cgid, minlength=gid.max() + 1)
    first = np.concatenate([[0], np.cumsum(count)])
    if np.any(count[pgid] == 0):
        raise RuntimeError("triangulation produced a vertex that is not a boundary corner")
    out = by_group[first[pgid]]
    multi = np.flatnonzero(count[pgid] > 1)
    if len(multi):
        found = np.zeros(len(multi), dtype=bool)
        g = pgid[multi]
        for j in range(int(count[g].max())):
            has = (~found) & (count[g] > j)
            cand = by_group[first[g[has]] + j]
            ok = _in_wedge(b, cand, inward[multi[has]])
            sel = multi[has][ok]
            out[sel] = cand[ok]
            found[np.flatnonzero(has)[ok]] = True
        if not found.all():
            raise RuntimeError("a cell at a pinch point fits no wedge")
    return out


# --- half-edge faces shared by both methods -------------------------------------------------


@njit(cache=True)
def _trace_faces(origin, nxt, alive):
    """Faces of the half-edge cycles: (face of each half-edge, face ptr, half-edges in order)."""
    n = len(origin)
    face = np.full(n, -1, np.int64)
    order = np.empty(n, np.int64)
    ptr = [0]
    k = 0
    f = 0
    for s in range(n):
        if not alive[s] or face[s] >= 0:
            continue
        e = s
        while face[e] < 0:
            face[e] = f
            order[k] = e
            k += 1
            e = nxt[e]
        ptr.append(k)
        f += 1
    return face, np.array(ptr, np.int64), order[:k]


def _assemble(
    b: _Boundary, bounds, origin: np.ndarray, nxt: np.ndarray, twin: np.ndarray,
    alive: np.ndarray,
) -> Topology:
    """Topology from counter-clockwise half-edge faces (twin -1 marks a wall)."""
    face, cell_ptr, order = _trace_faces(origin, nxt, alive)
    cut_he = np.flatnonzero(alive & (twin > np.arange(len(twin))))
    cut_of_he = np.full(len(origin), -1, dtype=np.int32)
    cut_of_he[cut_he] = np.arange(len(cut_he))
    cut_of_he[twin[cut_he]] = np.arange(len(cut_he))
    cell_corners = origin[order]
    return Topology(
        corners=b.corners,
        corner_reflex=b.reflex,
        ring_ptr=b.ring_ptr,
        ring_corners=np.arange(len(b.corners), dtype=np.int32),
        ring_component=b.ring_component,
        ring_is_hole=b.ring_is_hole,
        cell_ptr=cell_ptr,
        cell_corners=cell_corners.astype(np.int32),
        cell_edge_cutline=cut_of_he[order],
        cutlines=np.stack([origin[cut_he], origin[twin[cut_he]]], axis=1).astype(np.int32),
        cutline_cells=np.stack([face[cut_he], face[twin[cut_he]]], axis=1).astype(np.int32),
        cell_component=b.corner_component[cell_corners[cell_ptr[:-1]]].astype(np.int32),
        component_holes=b.component_holes,
        bounds=np.asarray(bounds, dtype=np.float64),
    )


# --- Hertel-Mehlhorn -------------------------------------------------------------------------


def _triangulate(b: _Boundary) -> np.ndarray:
    """(T, 3) corner ids of a constrained Delaunay triangulation, each triangle CCW."""
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(b.polygons))
    xy = shapely.get_coordinates(tris).reshape(-1, 4, 2)[:, :3]
    ccw = _cross(xy[:, 0], xy[:, 1], xy[:, 2]) > 0
    xy[~ccw] = xy[~ccw][:, ::-1]
    inward = xy.mean(axis=1, keepdims=True) - xy  # from each vertex into its triangle
    ids = _locate_corners(b, xy.reshape(-1, 2), inward.reshape(-1, 2))
    return ids.reshape(-1, 3)


def _twins(origin: np.ndarray, dst: np.ndarray, n_corners: int) -> np.ndarray:
    """Opposite half-edge of each half-edge (-1 if it has none, i.e. a wall)."""
    key = origin.astype(np.int64) * n_corners + dst
    order = np.argsort(key)
    rev = dst.astype(np.int64) * n_corners + origin
    pos = np.minimum(np.searchsorted(key[order], rev), len(key) - 1)
    return np.where(key[order][pos] == rev, order[pos], -1)


@njit(cache=True)
def _stays_convex(xy, origin, nxt, prv, e, f):
    """Whether dropping diagonal e (twin f) leaves the merged face convex at origin(e)."""
    a = xy[origin[prv[e]]]
    v = xy[origin[e]]
    c = xy[origin[nxt[nxt[f]]]]
    return (v[0] - a[0]) * (c[1] - v[1]) - (v[1] - a[1]) * (c[0] - v[0]) >= 0


@njit(cache=True)
def _hm_merge(xy, origin, nxt, prv, twin, order):
    """Drop each diagonal (in ``order``) whose removal keeps both of its ends convex.

    Angles only grow as diagonals go, so one pass makes every remaining diagonal essential.
    """
    alive = np.ones(len(origin), np.bool_)
    for h in order:
        t = twin[h]
        if _stays_convex(xy, origin, nxt, prv, h, t) and _stays_convex(xy, origin, nxt, prv, t, h):
            nxt[prv[h]] = nxt[t]
            prv[nxt[t]] = prv[h]
            nxt[prv[t]] = nxt[h]
            prv[nxt[h]] = prv[t]
            alive[h] = False
            alive[t] = False
    return alive


def _dissect_hm(b: _Boundary, bounds) -> Topology:
    tri = _triangulate(b)
    n = tri.size
    origin = tri.ravel()
    k = np.arange(n)
    nxt = k - k % 3 + (k + 1) % 3
    prv = k - k % 3 + (k + 2) % 3
    dst = origin[nxt]
    twin = _twins(origin, dst, len(b.corners))
    walls = twin < 0
    if walls.sum() != len(b.corners) or np.any(b.nxt[origin[walls]] != dst[walls]):
        raise RuntimeError("triangulation walls do not match the free-space boundary")
    diag = np.flatnonzero(twin > k)
    seg = b.corners[dst[diag]] - b.corners[origin[diag]]
    order = diag[np.argsort(-np.hypot(seg[:, 0], seg[:, 1]), kind="stable")]
    alive = _hm_merge(b.corners, origin, nxt, prv, twin, order)
    return _assemble(b, bounds, origin, nxt, twin, alive)


# --- the authors' method: cut each reflex angle to its nearest visible vertex ----------------


def _wedge_angle(b: _Boundary, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Angle of direction ``d`` at corner ``c``, counter-clockwise from its outgoing wall."""
    e1 = b.corners[b.nxt[c]] - b.corners[c]
    cr = e1[..., 0] * d[..., 1] - e1[..., 1] * d[..., 0]
    dt = e1[..., 0] * d[..., 0] + e1[..., 1] * d[..., 1]
    return np.mod(np.arctan2(cr, dt), 2 * np.pi)


@njit(cache=True)
def _orient(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


@njit(cache=True)
def _visible(xy, p, q, seg_a, seg_b, n_seg):
    """Whether segment p-q (two corners) meets no corner and no boundary or cut in between."""
    lo_x, hi_x = min(p[0], q[0]), max(p[0], q[0])
    lo_y, hi_y = min(p[1], q[1]), max(p[1], q[1])
    for i in range(len(xy)):
        r = xy[i]
        if r[0] < lo_x or r[0] > hi_x or r[1] < lo_y or r[1] > hi_y:
            continue
        if _orient(p, q, r) == 0 and not (r[0] == p[0] and r[1] == p[1]) and not (
            r[0] == q[0] and r[1] == q[1]
        ):
            return False
    for i in range(n_seg):
        a = seg_a[i]
        b = seg_b[i]
        if max(a[0], b[0]) < lo_x or min(a[0], b[0]) > hi_x:
            continue
        if max(a[1], b[1]) < lo_y or min(a[1], b[1]) > hi_y:
            continue
        shares = False
        for s in (a, b):
            if (s[0] == p[0] and s[1] == p[1]) or (s[0] == q[0] and s[1] == q[1]):
                shares = True
        if shares:
            continue  # overlap along it would put a corner on p-q, tested above
        d1 = _orient(p, q, a)
        d2 = _orient(p, q, b)
        d3 = _orient(a, b, p)
        d4 = _orient(a, b, q)
        if d1 * d2 <= 0 and d3 * d4 <= 0:
            return False
    return True


@njit(cache=True)
def _nearest_visible(xy, nxt, prv, reflex, comp, c, lo, hi, seg_a, seg_b, n_seg):
    """Nearest corner seen from c strictly inside its angle (lo, hi), entering the right wedge.

    Angles are measured counter-clockwise from c's outgoing wall; -1 if there is none.
    """
    p = xy[c]
    e1 = xy[nxt[c]] - p
    eps = 1e-12
    n = len(xy)
    dist = np.full(n, np.inf)
    for u in range(n):
        if comp[u] != comp[c]:
            continue
        d = xy[u] - p
        if d[0] == 0 and d[1] == 0:
            continue
        ang = np.arctan2(e1[0] * d[1] - e1[1] * d[0], e1[0] * d[0] + e1[1] * d[1])
        if ang < 0:
            ang += 2 * np.pi
        if not (lo + eps < ang < hi - eps):
            continue
        # The cut must enter u's own wedge (at a pinch, only one copy qualifies).
        q = xy[u]
        f1 = xy[nxt[u]] - q
        f2 = xy[prv[u]] - q
        s1 = f1[0] * -d[1] - f1[1] * -d[0] > 0
        s2 = -d[0] * f2[1] - -d[1] * f2[0] > 0
        if (s1 or s2) if reflex[u] else (s1 and s2):
            dist[u] = d[0] * d[0] + d[1] * d[1]
    for u in np.argsort(dist):
        if dist[u] == np.inf:
            break
        if _visible(xy, p, xy[u], seg_a, seg_b, n_seg):
            return u
    return -1


def _dissect_authors(b: _Boundary, bounds) -> Topology:
    n = len(b.corners)
    xy = b.corners
    theta = _wedge_angle(b, np.arange(n), xy[b.prv] - xy)
    cap = n + 2 * int(b.reflex.sum()) + 8
    seg_a = np.empty((cap, 2))
    seg_b = np.empty((cap, 2))
    seg_a[:n], seg_b[:n] = xy, xy[b.nxt]
    n_seg = n
    cut_ends: list[tuple[int, int]] = []
    cut_angles: list[tuple[float, float]] = []
    angles: dict[int, list[float]] = {}
    for c in np.flatnonzero(b.reflex):
        while True:
            stops = [0.0, *angles.get(c, []), float(theta[c])]
            gaps = np.diff(stops)
            wide = int(np.argmax(gaps))
            if gaps[wide] <= np.pi + 1e-12:
                break
            u = _nearest_visible(xy, b.nxt, b.prv, b.reflex, b.corner_component, c,
                                 stops[wide], stops[wide + 1], seg_a, seg_b, n_seg)
            if u < 0:
                raise RuntimeError(f"no visible vertex inside the reflex angle at {xy[c]}")
            if n_seg == cap:
                seg_a = np.concatenate([seg_a, np.empty_like(seg_a)])
                seg_b = np.concatenate([seg_b, np.empty_like(seg_b)])
                cap *= 2
            seg_a[n_seg], seg_b[n_seg] = xy[c], xy[u]
            n_seg += 1
            at_c = float(_wedge_angle(b, c, xy[u] - xy[c]))
            at_u = float(_wedge_angle(b, u, xy[c] - xy[u]))
            bisect.insort(angles.setdefault(c, []), at_c)
            bisect.insort(angles.setdefault(int(u), []), at_u)
            cut_ends.append((int(c), int(u)))
            cut_angles.append((at_c, at_u))
    # Half-edges: wall c (c -> nxt[c]), then each cut j as n + 2j (c -> u) and n + 2j + 1.
    ends = np.array(cut_ends, dtype=np.int64).reshape(-1, 2)
    ang = np.array(cut_angles).reshape(-1, 2)
    origin = np.concatenate([np.arange(n), ends.ravel()])
    dst = np.concatenate([b.nxt, ends[:, ::-1].ravel()])
    out_ang = np.concatenate([np.zeros(n), ang.ravel()])
    twin = np.concatenate([np.full(n, -1), n + (np.arange(2 * len(ends)) ^ 1)])
    back_ang = np.concatenate([theta[b.nxt], ang[:, ::-1].ravel()])
    # Next half-edge of a face: the first outgoing edge clockwise from the way back.
    key = origin * 8.0 + out_ang
    order = np.argsort(key)
    pos = np.searchsorted(key[order], dst * 8.0 + back_ang, side="left") - 1
    nxt = order[pos]
    return _assemble(b, bounds, origin, nxt, twin, np.ones(len(origin), dtype=bool))


def dissect(
    polygons: list[shapely.Polygon],
    bounds: tuple[float, float, float, float],
    method: str = DEFAULT_METHOD,
) -> Topology:
    """Convex cells and cutlines of the free space ``polygons`` (one per connected component).

    ``bounds`` is stored as is. ``method`` is ``"hm"`` (triangulate, then Hertel-Mehlhorn) or
    ``"authors"`` (cut each reflex corner to its nearest visible vertex); see docs/dissection.md.
    Cutline ``e`` runs ``cutlines[e, 0] -> cutlines[e, 1]`` along the counter-clockwise boundary
    of cell ``cutline_cells[e, 0]`` (and backwards along ``cutline_cells[e, 1]``).
    """
    if method not in METHODS:
        raise CdtError(f"unknown dissection method {method!r} (choose from {', '.join(METHODS)})")
    b = _prepare(list(polygons))
    return _dissect_hm(b, bounds) if method == "hm" else _dissect_authors(b, bounds)
