"""Steiner rings around long convex chains, so that no cutline of their fan is long.

Every vertex of a round obstacle (a pond exported as an n-gon, the tips of a gear) sees only
its neighbours and far corners, so a dissection on the boundary's vertices alone is a fan of
long thin cells, and the exact envelope on each long cutline has O(n) pieces as the tangent
point seen from it sweeps along the obstacle: O(n^2) in all (docs/profile.md, "SetInit on
fans"). Graded rings of extra vertices around the obstacle's convex hull cut the fan short:
ring k lies at height h_k = h_0 4^k over the hull, with a point at every 2^k-th hull vertex, so
a cell edge between rings k and k + 1 sees O(2^k) tangent points and there are O(n / 2^k)
of them: O(n) pieces a ring, O(n log n) in all. The triangulation then connects each hull
vertex to the ring points near it instead of to the domain's corners.

A Steiner point is a corner of cells only: it is on no ring, never reflex, so never a root
of SetInit. Each is kept only when it is strictly outside its hull (exact orientation
against both hull edges at its vertex) and at least half its height from every wall of its
free-space component (a float distance, checked with that whole margin, so rounding cannot
place it on or across a wall); dropping points is always safe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from cdt_cli.geometry.predicates import orient_signs

#: Convex hulls of fewer vertices get no rings: their fans stay short.
FAN_CHAIN = 128
#: A ring of fewer points is not laid (the last ring's cells reach the domain's corners).
MIN_RING_POINTS = 8


@dataclass
class Steiner:
    """Extra vertices of a dissection and the ring edges between them (constraints of the
    triangulation, so that it cannot skip a ring): coordinates and component of each point."""

    xy: np.ndarray  # (S, 2) float64
    component: np.ndarray  # (S,) int
    edges: np.ndarray  # (F, 2) int64 point ids

    @classmethod
    def none(cls) -> Steiner:
        return cls(np.empty((0, 2)), np.empty(0, dtype=np.int64), np.empty((0, 2), np.int64))


def _hull(xy: np.ndarray) -> np.ndarray:
    """Convex hull vertices of ``xy``, counter-clockwise, without the closing point."""
    hull = shapely.convex_hull(shapely.multipoints(xy))
    if not isinstance(hull, shapely.Polygon):
        return np.empty((0, 2))
    ring = np.asarray(hull.exterior.coords)[:-1]
    area2 = np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
    return ring if area2 > 0 else ring[::-1].copy()


def _rings(hull: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """The graded rings around one counter-clockwise convex hull (see the module): each ring's
    points in order (NaN where a point is not strictly outside the hull) and its height."""
    m = len(hull)
    nxt, prev = np.roll(hull, -1, axis=0), np.roll(hull, 1, axis=0)
    edge = nxt - hull
    length = np.hypot(edge[:, 0], edge[:, 1])
    out_normal = np.column_stack([edge[:, 1], -edge[:, 0]]) / length[:, None]
    normal = out_normal + np.roll(out_normal, 1, axis=0)  # edges into and out of each vertex
    normal /= np.hypot(normal[:, 0], normal[:, 1])[:, None]
    perimeter = float(length.sum())
    spacing, radius = perimeter / m, perimeter / (2 * np.pi)
    height = spacing * spacing / (2 * radius)
    rings = []
    step = 1
    while m // step >= MIN_RING_POINTS and height <= radius:
        at = np.arange(0, m, step)
        p, a, z = hull[at], nxt[at], prev[at]
        q = p + height * normal[at]
        # strictly outside both hull edges at the vertex, decided exactly on the floats
        out = (orient_signs(p[:, 0], p[:, 1], a[:, 0], a[:, 1], q[:, 0], q[:, 1]) < 0) & (
            orient_signs(z[:, 0], z[:, 1], p[:, 0], p[:, 1], q[:, 0], q[:, 1]) < 0
        )
        q[~out] = np.nan
        rings.append((q, height))
        step *= 2
        height *= 4
    return rings


def _walls(poly: shapely.Polygon) -> shapely.STRtree:
    """A search tree of the boundary segments of ``poly``."""
    walls = shapely.get_parts(shapely.boundary(poly))
    coords = np.concatenate([np.asarray(w.coords) for w in walls])
    ends = np.concatenate([np.r_[np.ones(len(w.coords) - 1, bool), False] for w in walls])[:-1]
    return shapely.STRtree(shapely.linestrings(np.stack([coords[:-1][ends], coords[1:][ends]], 1)))


def _near(tree: shapely.STRtree, geoms: np.ndarray, margin: np.ndarray) -> np.ndarray:
    """(2, N) pairs (geometry, tree item) within ``margin`` of each other."""
    if len(geoms) == 0:
        return np.empty((2, 0), np.int64)
    return tree.query(geoms, predicate="dwithin", distance=margin)


def _hull_rings(corners, ring_ptr, ring_is_hole, min_chain):
    """Every candidate ring around the holes with long hulls: (hole ring id, points, height)."""
    for j in np.flatnonzero(ring_is_hole):
        lo, hi = int(ring_ptr[j]), int(ring_ptr[j + 1])
        if hi - lo < min_chain:
            continue
        hull = _hull(corners[lo:hi])
        if len(hull) >= max(min_chain, 3):
            for q, height in _rings(hull):
                yield j, q, height


def fan_steiner(
    corners: np.ndarray,
    ring_ptr: np.ndarray,
    ring_is_hole: np.ndarray,
    ring_component: np.ndarray,
    polygons: np.ndarray,
    min_chain: int | None = FAN_CHAIN,
) -> Steiner:
    """Steiner rings around every hole ring whose convex hull has ``min_chain`` vertices or
    more (None: none), each point strictly inside the free space and each ring edge clear of
    every wall and of every other ring's edges (see the module docstring)."""
    if min_chain is None:
        return Steiner.none()
    rings = list(_hull_rings(corners, ring_ptr, ring_is_hole, min_chain))
    if not rings:
        return Steiner.none()
    q = np.vstack([r[1] for r in rings])
    size = [len(r[1]) for r in rings]
    height = np.repeat([r[2] for r in rings], size)
    comp = np.repeat([ring_component[r[0]] for r in rings], size).astype(np.int64)
    # ring edges: each point to the next of its ring (cyclically)
    first = np.repeat(np.cumsum([0, *size[:-1]]), size)
    local = np.arange(len(q)) - first
    after = first + (local + 1) % np.repeat(size, size)
    ok = ~np.isnan(q[:, 0])
    for k in np.unique(comp):
        sel = np.flatnonzero(ok & (comp == k))
        poly = polygons[k]
        inside = shapely.contains_xy(poly, q[sel, 0], q[sel, 1])
        near = _near(_walls(poly), shapely.points(q[sel]), height[sel] / 2)[0]
        inside[near] = False
        ok[sel] = inside
    a = np.flatnonzero(ok & ok[after])
    b = after[a]
    segs = shapely.linestrings(np.stack([q[a], q[b]], axis=1))
    edge_ok = np.ones(len(a), dtype=bool)
    for k in np.unique(comp[a]):
        sel = np.flatnonzero(comp[a] == k)
        edge_ok[sel[_near(_walls(polygons[k]), segs[sel], height[a[sel]] / 2)[0]]] = False
    # ring edges that come near each other (other than at a shared end) are left out: the
    # triangulation refuses crossing constraints
    i, j = _near(shapely.STRtree(segs), segs, height[a] / 4)
    shared = (a[i] == a[j]) | (a[i] == b[j]) | (b[i] == a[j]) | (b[i] == b[j])
    edge_ok[i[~shared]] = False
    edge_ok[j[~shared]] = False
    # one vertex per point: a point another ring also has goes, with its edges
    _, once = np.unique(q[ok], axis=0, return_index=True)
    dup = np.flatnonzero(ok)[np.setdiff1d(np.arange(int(ok.sum())), once)]
    ok[dup] = False
    edge_ok &= ok[a] & ok[b]
    ids = np.cumsum(ok) - 1
    edges = np.stack([ids[a[edge_ok]], ids[b[edge_ok]]], axis=1).astype(np.int64)
    return Steiner(np.ascontiguousarray(q[ok]), comp[ok], edges.reshape(-1, 2))
