"""Convex dissection of the free space into cells joined by cutlines (no Steiner points).

Two methods build the same :class:`~cdt_cli.mesh.topology.Topology`:

- ``"hm"``: a constrained Delaunay triangulation merged by Hertel-Mehlhorn (drop a diagonal
  when both of its ends stay convex; the best of three diagonal orders).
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
from fractions import Fraction

import numpy as np
import pythoncdt
import shapely

from cdt_cli.errors import CdtError
from cdt_cli.geometry.predicates import orient_sign, orient_signs
from cdt_cli.geometry.tolerances import MACHINE_EPS
from cdt_cli.mesh import _dissection as _k
from cdt_cli.mesh.fans import FAN_CHAIN, fan_steiner
from cdt_cli.mesh.fans import Steiner as _Steiner
from cdt_cli.mesh.topology import Topology, next_in_polygon

METHODS = ("hm", "authors")
DEFAULT_METHOD = "hm"
#: What to try when free-space geometry is valid but too degenerate to dissect (docs/robustness.md).
_ADVICE = "try a small --simplify (e.g. 0.01 map units), or --close 1 on a raster map"


def _cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z of (a - o) x (b - o), row-wise."""
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
        b[..., 0] - o[..., 0]
    )


def _turn(prev: np.ndarray, cur: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Sign of the turn prev -> cur -> nxt: +1 left, -1 right, 0 collinear, decided exactly on
    the coordinates (the dissection runs in the map's local frame, where rounding in a map's
    own coordinates is gone; a tolerance here dropped or noded vertices 1e-12 from a line and
    broke the tracing of valid maps)."""
    return orient_signs(prev[:, 0], prev[:, 1], cur[:, 0], cur[:, 1], nxt[:, 0], nxt[:, 1])


def _ring_layout(rid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first index, size) of the ring of each vertex, rings stored contiguously by id."""
    starts = np.flatnonzero(np.r_[True, rid[1:] != rid[:-1]])
    sizes = np.diff(np.r_[starts, len(rid)])
    return np.repeat(starts, sizes), np.repeat(sizes, sizes)


def _links(rid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Next and previous vertex of each vertex of rings stored contiguously (ring ids ``rid``)."""
    base, size = _ring_layout(rid)
    local = np.arange(len(rid)) - base
    return base + (local + 1) % size, base + (local - 1) % size


def _clean(xy: np.ndarray, rid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop repeated and collinear vertices (rings keep their ids; some may become empty)."""
    _, prv = _links(rid)
    keep = np.any(xy != xy[prv], axis=1)
    xy, rid = xy[keep], rid[keep]
    nxt, prv = _links(rid)
    keep = _turn(xy[prv], xy, xy[nxt]) != 0
    return xy[keep], rid[keep]


def _orient_rings(xy: np.ndarray, rid: np.ndarray, is_ext: np.ndarray) -> np.ndarray:
    """Reverse rings as needed so that free space is on the left (exterior CCW, holes CW)."""
    flip = (_area_signs(xy, rid, len(is_ext)) > 0) != is_ext
    base, size = _ring_layout(rid)
    idx = np.arange(len(rid))
    dest = np.where(flip[rid], 2 * base + size - 1 - idx, idx)
    out = np.empty_like(xy)
    out[dest] = xy
    return out


def _area_signs(xy: np.ndarray, rid: np.ndarray, n_rings: int) -> np.ndarray:
    """The sign of each ring's signed area, exactly: the shoelace sum in floats where it is
    larger than its rounding error (a sum of n products is within (n + 2) eps of the sum of
    their magnitudes), else in rationals on the floats (a sliver ring of almost no area)."""
    nxt, _ = _links(rid)
    left, right = xy[:, 0] * xy[nxt, 1], xy[nxt, 0] * xy[:, 1]
    area2 = np.bincount(rid, left - right, n_rings)
    size = np.bincount(rid, minlength=n_rings)
    bound = (size + 2) * MACHINE_EPS * np.bincount(rid, np.abs(left) + np.abs(right), n_rings)
    signs = np.sign(area2)
    for j in np.flatnonzero(np.abs(area2) <= bound):
        ring = xy[rid == j].tolist()
        exact = sum(
            Fraction(x0) * Fraction(y1) - Fraction(x1) * Fraction(y0)
            for (x0, y0), (x1, y1) in zip(ring, ring[1:] + ring[:1], strict=True)
        )
        signs[j] = (exact > 0) - (exact < 0)
    return signs


def _vertex_grid(xy: np.ndarray) -> tuple:
    """Vertices bucketed in a grid of about one vertex a square, for the touch scan:
    (x0, y0, side, nx, ny, bucket ptr, vertices by bucket), buckets row-major."""
    lo = xy.min(axis=0)
    span = xy.max(axis=0) - lo
    side = float(np.sqrt(span[0] * span[1] / len(xy))) or float(span.max()) or 1.0
    # a sliver of a map (1e100 wide, 1e-100 high) would want 1e100 squares on its long side:
    # at most 2 per vertex along either side keeps the grid within about 5 squares a vertex
    side = max(side, float(span.max()) / (2 * len(xy)))
    nx, ny = (int(v // side) + 1 for v in span)
    ij = np.floor((xy - lo) / side)
    i = np.clip(ij[:, 0], 0, nx - 1).astype(np.int64)
    j = np.clip(ij[:, 1], 0, ny - 1).astype(np.int64)
    bucket = j * nx + i
    ptr = np.concatenate([[0], np.cumsum(np.bincount(bucket, minlength=nx * ny))])
    return float(lo[0]), float(lo[1]), side, nx, ny, ptr, np.argsort(bucket, kind="stable")


def _node(xy: np.ndarray, rid: np.ndarray):
    """Insert every vertex that touches the inside of an edge into that edge.

    A hole may touch the shell (or another hole, or another component) with a vertex lying
    on the other's edge; after noding every touch point is a vertex of every ring through it,
    so the boundary can be traced wedge by wedge and both triangulators see the same vertices.
    """
    nxt, _ = _links(rid)
    args = (np.ascontiguousarray(xy), nxt, *_vertex_grid(xy))
    found = _k.touching(*args, np.empty(0, np.int64), np.empty(0, np.int64))
    if found == 0:
        return xy, rid
    seg_i, pt_i = np.empty(found, np.int64), np.empty(found, np.int64)
    _k.touching(*args, seg_i, pt_i)
    p, a, b = xy[pt_i], xy[seg_i], xy[nxt[seg_i]]
    t = np.einsum("ij,ij->i", p - a, b - a) / np.einsum("ij,ij->i", b - a, b - a)
    # Within a ring, vertex k sorts at 2k and a point inserted on edge k at 2k + t.
    pos = np.arange(len(rid)) - np.searchsorted(rid, rid)
    key = np.concatenate([2.0 * pos, 2.0 * pos[seg_i] + t])
    ring = np.concatenate([rid, rid[seg_i]])
    order = np.lexsort((key, ring))
    xy, rid = np.concatenate([xy, p])[order], ring[order]
    _, prv = _links(rid)
    keep = np.any(xy != xy[prv], axis=1)
    return xy[keep], rid[keep]


def _coord_ids(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ids, unique coordinates): equal coordinates share an id (exact comparison)."""
    key = np.ascontiguousarray(xy, dtype=np.float64).view(np.complex128).ravel()
    uniq, inv = np.unique(key, return_inverse=True)
    return inv.ravel(), np.stack([uniq.real, uniq.imag], axis=1)


def _trace(xy: np.ndarray, rid: np.ndarray, vid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Re-trace the boundary so that each vertex visit is one wedge: (vertex order, ring ptr).

    Where free space touches itself the walk turns into the touching ring, so holes that
    touch each other merge into one ring and holes touching the shell into the exterior.
    ``vid``: coordinate ids of the vertices (``_coord_ids``).
    """
    nxt, _ = _links(rid)
    outdeg = np.bincount(vid)
    arriving = np.flatnonzero(outdeg[vid[nxt]] > 1)
    if len(arriving):
        by_vid = np.argsort(vid, kind="stable")
        vptr = np.concatenate([[0], np.cumsum(outdeg)])
        succ = nxt.copy()
        _k.turn_into(np.ascontiguousarray(xy), nxt, vid, by_vid, vptr, arriving, succ)
        nxt = succ
    _, ptr, order = _cycles(nxt, np.ones(len(nxt), dtype=np.bool_))
    return order, ptr


@dataclass
class _Boundary:
    """Free-space boundary as wedge corners, plus the cleaned rings to triangulate."""

    corners: np.ndarray  # (V, 2)
    nxt: np.ndarray  # (V,) next corner along its ring (free space on the left)
    prv: np.ndarray  # (V,)
    reflex: np.ndarray  # (V,) bool
    corner_component: np.ndarray  # (V,)
    ring_ptr: np.ndarray
    ring_component: np.ndarray
    ring_is_hole: np.ndarray
    component_holes: np.ndarray
    noded_xy: np.ndarray  # cleaned, oriented, noded input rings (before tracing)
    noded_rid: np.ndarray
    noded_ring_poly: np.ndarray
    noded_vid: np.ndarray  # coordinate id of each noded vertex (``_coord_ids``)
    uniq: np.ndarray  # (U, 2) the coordinates of the ids
    corner_vid: np.ndarray  # (V,) coordinate id of each corner
    polygons: np.ndarray  # the input polygons


def _check_input(polygons, valid: bool) -> np.ndarray:
    polys = np.asarray(list(polygons), dtype=object)
    if len(polys) == 0:
        raise CdtError("no free space to dissect")
    for k, poly in enumerate(polys):
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            raise CdtError(f"free-space component {k} is not a non-empty polygon")
    ok = np.ones(len(polys), dtype=bool) if valid else shapely.is_valid(polys)
    if not ok.all():
        k = int(np.argmin(ok))
        raise CdtError(f"free-space component {k} is invalid: {shapely.is_valid_reason(polys[k])}")
    if not np.isfinite(shapely.get_coordinates(polys)).all():
        raise CdtError("free space has non-finite coordinates")
    return polys


def _prepare(polygons, valid: bool = False) -> _Boundary:
    """Orient, clean (no repeated or collinear vertices), node and trace every component."""
    polys = _check_input(polygons, valid)
    rings, ring_poly = shapely.get_rings(polys, return_index=True)
    is_ext = np.r_[True, ring_poly[1:] != ring_poly[:-1]]
    xy, rid = shapely.get_coordinates(rings, return_index=True)
    closing = np.r_[rid[1:] != rid[:-1], True]
    xy, rid = _clean(xy[~closing], rid[~closing])
    size = np.bincount(rid, minlength=len(rings))
    if np.any(size[is_ext] < 3):
        raise CdtError(f"free-space component {int(np.argmax(size[is_ext] < 3))} has no area")
    keep = size[rid] >= 3  # a hole reduced to a segment has no area: nothing to avoid
    xy, rid = xy[keep], rid[keep]
    xy = _orient_rings(xy, rid, is_ext)
    xy, rid = _node(xy, rid)
    vid, uniq = _coord_ids(xy)
    order, ptr = _trace(xy, rid, vid)
    sizes = np.diff(ptr)
    traced_poly = ring_poly[rid[order[ptr[:-1]]]]
    pts = xy[order]
    tnxt = next_in_polygon(ptr)
    area2 = np.add.reduceat(pts[:, 0] * pts[tnxt, 1] - pts[tnxt, 0] * pts[:, 1], ptr[:-1])
    hole = area2 < 0
    n_ext = np.bincount(traced_poly[~hole], minlength=len(polys))
    if np.any(n_ext != 1):
        raise CdtError(
            f"free-space component {int(np.argmax(n_ext != 1))}: boundary does not "
            f"trace to one exterior (it touches itself where it should not); {_ADVICE}"
        )
    rank = np.lexsort((hole, traced_poly))  # per component: the exterior, then its holes
    new_ring = np.argsort(rank)[np.repeat(np.arange(len(sizes)), sizes)]
    by_ring = np.argsort(new_ring, kind="stable")
    corners = pts[by_ring]
    sizes = sizes[rank]
    ring_ptr = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    cnxt, cprv = _links(np.repeat(np.arange(len(sizes)), sizes))
    ring_component = traced_poly[rank].astype(np.int32)
    ring_is_hole = hole[rank]
    # A wedge of exactly 180 degrees can only remain where free space touches itself or
    # another component; it is not reflex.
    return _Boundary(
        corners=corners,
        nxt=cnxt,
        prv=cprv,
        reflex=_turn(corners[cprv], corners, corners[cnxt]) < 0,
        corner_component=np.repeat(ring_component, sizes),
        ring_ptr=ring_ptr,
        ring_component=ring_component,
        ring_is_hole=ring_is_hole,
        component_holes=np.bincount(ring_component[ring_is_hole], minlength=len(polys)).astype(
            np.int32
        ),
        noded_xy=xy,
        noded_rid=rid,
        noded_ring_poly=ring_poly,
        noded_vid=vid,
        uniq=uniq,
        corner_vid=vid[order][by_ring],
        polygons=polys,
    )


def _in_wedge(b: _Boundary, c: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Whether a triangle at corner ``c``, whose next vertex counter-clockwise is ``q``, lies in
    c's free-space wedge, decided exactly: its first edge's direction q - p is in the wedge's
    angular range [e1, e2) counter-clockwise from the outgoing wall e1 to the incoming e2 (the
    triangle then runs on counter-clockwise inside the wedge; from e2 on it would leave it)."""
    p, a, z = b.corners[c], b.corners[b.nxt[c]], b.corners[b.prv[c]]

    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:  # sign of (u - p) x (v - p)
        return orient_signs(p[:, 0], p[:, 1], u[:, 0], u[:, 1], v[:, 0], v[:, 1]).astype(int)

    def same_way(u: np.ndarray, v: np.ndarray) -> np.ndarray:  # collinear u - p, v - p: aligned
        return np.all(np.sign(u - p) == np.sign(v - p), axis=1)

    def lower_half(v: np.ndarray) -> np.ndarray:  # angle from e1 in [pi, 2 pi)
        s = cross(a, v)
        return (s < 0) | ((s == 0) & ~same_way(a, v))

    hq, hz = lower_half(q), lower_half(z)
    return np.where(hq != hz, ~hq & hz, cross(q, z) > 0)


def _locate_corners(b: _Boundary, pgid: np.ndarray, toward: np.ndarray) -> np.ndarray:
    """Corner id of each point of coordinate id ``pgid``; at a pinch, the copy whose wedge
    holds the triangle whose next vertex counter-clockwise is ``toward``."""
    cgid = b.corner_vid
    by_group = np.argsort(cgid, kind="stable")
    count = np.bincount(cgid, minlength=len(b.uniq))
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
            ok = _in_wedge(b, cand, toward[multi[has]])
            sel = multi[has][ok]
            out[sel] = cand[ok]
            found[np.flatnonzero(has)[ok]] = True
        if not found.all():
            raise RuntimeError("a cell at a pinch point fits no wedge")
    return out


# --- half-edge faces shared by both methods -------------------------------------------------


def _cycles(succ: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cycles of the permutation ``succ`` over the alive elements, in CSR form:
    (cycle of each element or -1, cycle ptr, elements in cycle order)."""
    n = len(succ)
    cycle = np.full(n, -1, np.int64)
    ptr = np.empty(n + 1, np.int64)
    order = np.empty(n, np.int64)
    count = _k.cycles(np.ascontiguousarray(succ, np.int64), alive.view(np.uint8), cycle, ptr, order)
    return cycle, ptr[: count + 1].copy(), order[: ptr[count]].copy()


def _assemble(
    b: _Boundary,
    bounds,
    origin: np.ndarray,
    nxt: np.ndarray,
    twin: np.ndarray,
    alive: np.ndarray,
    steiner: _Steiner | None = None,
) -> Topology:
    """Topology from counter-clockwise half-edge faces (twin -1 marks a wall); corners after
    the boundary's are ``steiner``'s points."""
    steiner = steiner or _Steiner.none()
    face, cell_ptr, order = _cycles(nxt, alive)
    cut_he = np.flatnonzero(alive & (twin > np.arange(len(twin))))
    cut_of_he = np.full(len(origin), -1, dtype=np.int32)
    cut_of_he[cut_he] = np.arange(len(cut_he))
    cut_of_he[twin[cut_he]] = np.arange(len(cut_he))
    cell_corners = origin[order]
    corner_component = np.concatenate([b.corner_component, steiner.component])
    return Topology(
        corners=np.vstack([b.corners, steiner.xy]),
        corner_reflex=np.concatenate([b.reflex, np.zeros(len(steiner.xy), dtype=bool)]),
        ring_ptr=b.ring_ptr,
        ring_corners=np.arange(len(b.corners), dtype=np.int32),
        ring_component=b.ring_component,
        ring_is_hole=b.ring_is_hole,
        cell_ptr=cell_ptr,
        cell_corners=cell_corners.astype(np.int32),
        cell_edge_cutline=cut_of_he[order],
        cutlines=np.stack([origin[cut_he], origin[twin[cut_he]]], axis=1).astype(np.int32),
        cutline_cells=np.stack([face[cut_he], face[twin[cut_he]]], axis=1).astype(np.int32),
        cell_component=corner_component[cell_corners[cell_ptr[:-1]]].astype(np.int32),
        component_holes=b.component_holes,
        bounds=np.asarray(bounds, dtype=np.float64),
    )


# --- Hertel-Mehlhorn -------------------------------------------------------------------------


def _triangulate(b: _Boundary, steiner: _Steiner) -> np.ndarray:
    """(T, 3) corner ids of the constrained Delaunay triangulation of the free space, each
    triangle CCW; ``steiner``'s points (strictly inside the free space, with their ring edges as
    constraints) are corners V.. V + S - 1 after the boundary's V.

    CDT (``pythoncdt``: exact predicates, no Steiner points with intersections refused) on the
    noded rings, deduplicated by exact coordinates; triangles are kept by the even-odd depth
    of the walls around them, which keeps islands inside holes and counts a wall shared by two
    rings twice.
    """
    vid, uniq = b.noded_vid, b.uniq
    nxt, _ = _links(b.noded_rid)
    tri = pythoncdt.Triangulation(
        pythoncdt.VertexInsertionOrder.AUTO, pythoncdt.IntersectingConstraintEdges.NOT_ALLOWED, 0.0
    )
    tri.insert_vertices(np.vstack([uniq, steiner.xy]))
    ring_edges = np.stack([vid, vid[nxt]], axis=1)
    try:
        tri.insert_edges(np.vstack([ring_edges, steiner.edges + len(uniq)]).astype(np.uintc))
    except RuntimeError:  # noded polygons cross only where a vertex is within rounding of a wall
        raise CdtError(
            f"free-space walls cross after noding (a vertex within rounding of "
            f"another ring's edge); {_ADVICE}"
        ) from None
    if tri.vertices_count() != len(uniq) + len(steiner.xy) + 3:
        raise RuntimeError("triangulation added vertices to the free-space boundary")
    tris = tri.triangles_array()
    verts = np.ascontiguousarray(tris["vertices"])
    by_vid = np.argsort(vid, kind="stable")
    out_ptr = np.concatenate(
        [[0], np.cumsum(np.bincount(vid, minlength=len(uniq))), np.full(len(steiner.xy), len(vid))]
    )
    walls = np.empty(verts.shape, np.uint8)
    _k.wall_counts(verts, out_ptr, vid[nxt][by_vid], walls)
    keep = np.empty(len(verts), np.uint8)
    _k.inside_triangles(
        verts, np.ascontiguousarray(tris["neighbors"]), walls, keep, np.empty(len(verts), np.int64)
    )
    tid = verts[keep.view(bool)].astype(np.int64) - 3
    xy = np.vstack([uniq, steiner.xy])[tid]
    # a sliver between a vertex and a wall a rounding error away has an area float arithmetic
    # gets the sign of wrong: orient exactly
    p, q, r = xy[:, 0], xy[:, 1], xy[:, 2]
    ccw = orient_signs(p[:, 0], p[:, 1], q[:, 0], q[:, 1], r[:, 0], r[:, 1]) > 0
    xy[~ccw] = xy[~ccw][:, ::-1]
    tid[~ccw] = tid[~ccw][:, ::-1]
    toward = xy[:, [1, 2, 0]].reshape(-1, 2)  # each vertex's next one counter-clockwise
    tid = tid.ravel()
    ids = tid - len(uniq) + len(b.corners)  # Steiner vertices
    on_ring = tid < len(uniq)
    ids[on_ring] = _locate_corners(b, tid[on_ring], toward[on_ring])
    return ids.reshape(-1, 3)


def _twins(origin: np.ndarray, dst: np.ndarray, n_corners: int) -> np.ndarray:
    """Opposite half-edge of each half-edge (-1 if it has none, i.e. a wall)."""
    key = origin.astype(np.int64) * n_corners + dst
    order = np.argsort(key)
    rev = dst.astype(np.int64) * n_corners + origin
    pos = np.minimum(np.searchsorted(key[order], rev), len(key) - 1)
    return np.where(key[order][pos] == rev, order[pos], -1)


def _dissect_hm(b: _Boundary, bounds, steiner: _Steiner) -> Topology:
    tri = _triangulate(b, steiner)
    xy = np.vstack([b.corners, steiner.xy])
    n = tri.size
    origin = tri.ravel()
    k = np.arange(n)
    nxt = k - k % 3 + (k + 1) % 3
    prv = k - k % 3 + (k + 2) % 3
    dst = origin[nxt]
    twin = _twins(origin, dst, len(xy))
    walls = twin < 0
    if walls.sum() != len(b.corners) or np.any(b.nxt[origin[walls]] != dst[walls]):
        raise RuntimeError("triangulation walls do not match the free-space boundary")
    diag = np.flatnonzero(twin > k)
    seg = xy[dst[diag]] - xy[origin[diag]]
    by_length = diag[np.argsort(np.hypot(seg[:, 0], seg[:, 1]), kind="stable")]
    # No order wins everywhere (docs/dissection.md): merging is cheap next to triangulating,
    # so try longest first, shortest first and triangulation order, keep the fewest cells.
    best = None
    for order in (by_length[::-1].copy(), by_length, diag):
        links = nxt.copy(), prv.copy()
        alive = np.ones(n, dtype=bool)
        _k.hm_merge(xy, origin, *links, twin, order, alive.view(np.uint8))
        if best is None or alive.sum() < best[0].sum():
            best = alive, links[0]
    alive, nxt = best
    return _assemble(b, bounds, origin, nxt, twin, alive, steiner)


# --- the authors' method: cut each reflex angle to its nearest visible vertex ----------------


def _wedge_angle(b: _Boundary, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Angle of direction ``d`` at corner ``c``, counter-clockwise from its outgoing wall."""
    e1 = b.corners[b.nxt[c]] - b.corners[c]
    cr = e1[..., 0] * d[..., 1] - e1[..., 1] * d[..., 0]
    dt = e1[..., 0] * d[..., 0] + e1[..., 1] * d[..., 1]
    return np.mod(np.arctan2(cr, dt), 2 * np.pi)


def _dissect_authors(b: _Boundary, bounds) -> Topology:
    n = len(b.corners)
    xy = b.corners
    theta = _wedge_angle(b, np.arange(n), xy[b.prv] - xy)
    cap = n + 2 * int(b.reflex.sum()) + 8
    seg = np.empty((cap, 4))  # walls, then cuts: ax, ay, bx, by
    seg[:n, :2], seg[:n, 2:] = xy, xy[b.nxt]
    n_seg = n
    reflex = b.reflex.view(np.uint8)
    comp = b.corner_component.astype(np.int64)
    dist = np.empty(n)
    cut_ends: list[tuple[int, int]] = []
    cut_angles: list[tuple[float, float]] = []
    # per corner, its cuts so far: (angle from the outgoing wall, corner at the far end)
    angles: dict[int, list[tuple[float, int]]] = {}
    pts = xy.tolist()  # Python floats for the exact orientation test
    for c in np.flatnonzero(b.reflex):
        while True:
            stops = [(0.0, int(b.nxt[c])), *angles.get(c, []), (float(theta[c]), int(b.prv[c]))]
            # A gap is wider than 180 degrees iff its two sides turn clockwise, decided exactly
            # like the reflex test (a float angle test with a tolerance left a corner reflex
            # by 1.8e-14 rad uncut); the gaps sum to under 360 degrees, so one at most.
            wide = next(
                (
                    i
                    for i in range(len(stops) - 1)
                    if orient_sign(*pts[stops[i][1]], *pts[stops[i + 1][1]], *pts[c]) < 0
                ),
                -1,
            )
            if wide < 0:
                break
            # the nearest corner seen strictly inside that gap, entering its own wedge
            # (ties by corner id)
            _k.wedge_candidates(
                xy, b.nxt, b.prv, reflex, comp, c, stops[wide][0], stops[wide + 1][0], dist
            )
            u = _k.first_visible(xy, c, np.argsort(dist, kind="stable"), dist, seg, n_seg)
            if u < 0:
                raise RuntimeError(f"no visible vertex inside the reflex angle at {xy[c]}")
            if n_seg == cap:
                seg = np.concatenate([seg, np.empty_like(seg)])
                cap *= 2
            seg[n_seg, :2], seg[n_seg, 2:] = xy[c], xy[u]
            n_seg += 1
            at_c = float(_wedge_angle(b, c, xy[u] - xy[c]))
            at_u = float(_wedge_angle(b, u, xy[c] - xy[u]))
            bisect.insort(angles.setdefault(c, []), (at_c, int(u)))
            bisect.insort(angles.setdefault(int(u), []), (at_u, int(c)))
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
    *,
    valid: bool = False,
    fan_chain: int | None = FAN_CHAIN,
) -> Topology:
    """Convex cells and cutlines of the free space ``polygons`` (one per connected component).

    ``bounds`` is stored as is. ``method`` is ``"hm"`` (triangulate, then Hertel-Mehlhorn) or
    ``"authors"`` (cut each reflex corner to its nearest visible vertex); see docs/dissection.md.
    Cutline ``e`` runs ``cutlines[e, 0] -> cutlines[e, 1]`` along the counter-clockwise boundary
    of cell ``cutline_cells[e, 0]`` (and backwards along ``cutline_cells[e, 1]``).
    ``valid=True`` skips GEOS's validity check of the polygons, for callers that made them
    valid already (the free-space builders check their output): on a shell with 100k holes
    the check costs more than the whole dissection and grows faster than linearly.
    ``"hm"`` lays Steiner rings around every hole whose convex hull has ``fan_chain`` vertices or
    more (None: never), so that their fans keep no long cutline (``cdt_cli/mesh/fans.py``).
    """
    if method not in METHODS:
        raise CdtError(f"unknown dissection method {method!r} (choose from {', '.join(METHODS)})")
    b = _prepare(polygons, valid)
    if method == "authors":
        return _dissect_authors(b, bounds)
    steiner = fan_steiner(
        b.corners, b.ring_ptr, b.ring_is_hole, b.ring_component, b.polygons, fan_chain
    )
    return _dissect_hm(b, bounds, steiner)


def without_steiner(topo: Topology) -> Topology:
    """The same free space dissected on its boundary corners alone: a walk once round a Steiner
    point is contractible, so on ``topo`` a class can have many reduced cell walks, here one
    (planning/homotopy.py searches classes here)."""
    xy = topo.corners
    rings = [
        xy[topo.ring_corners[topo.ring_ptr[j] : topo.ring_ptr[j + 1]]]
        for j in range(len(topo.ring_ptr) - 1)
    ]
    polys = []
    for k in range(topo.n_components):
        own = np.flatnonzero(topo.ring_component == k)
        shell = [rings[j] for j in own if not topo.ring_is_hole[j]]
        polys.append(shapely.Polygon(shell[0], [rings[j] for j in own if topo.ring_is_hole[j]]))
    return dissect(polys, tuple(topo.bounds.tolist()), fan_chain=None, valid=True)
