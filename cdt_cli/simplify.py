"""Conservative one-sided simplification of free-space boundaries.

Boundaries traced from occupancy rasters are pixel staircases. Eroding them before a plain
Douglas-Peucker closes narrow corridors and leaves most staircases in place, so this module
simplifies without eroding: a run of vertices is replaced by its chord only when the whole run
lies on the obstacle side of (or on) the chord and within ``tol`` of it. The result only ever
gives free space up, in notches at most ``tol`` deep, and the chords of a digital straight line
run along the obstacle's outer corners, so a long staircase of any slope collapses to a few
vertices once ``tol`` exceeds its thickness (below sqrt(2) pixels for every slope).

The output vertices are a subsequence of the input vertices; vertices that occur twice in a
polygon (pinch points where rings touch) are always kept. ``simplify_polygons`` checks every
result (valid, covered by its input, no new ring contacts) and retries a failing polygon with a
halved tolerance, down to the input itself.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numba import njit

from cdt_cli.errors import CdtError, finite_nonnegative

#: Halvings of the tolerance tried for a polygon whose result fails a check before keeping it.
MAX_HALVINGS = 4


@njit(cache=True)
def _orient(ax, ay, bx, by, cx, cy):
    """Sign of the turn a -> b -> c (exact for integral coordinates below 2**25)."""
    d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return 1 if d > 0 else (-1 if d < 0 else 0)


@njit(cache=True)
def _meets_elsewhere(ax, ay, bx, by, ux, uy, vx, vy):
    """True if segments ab and uv share a point other than a or b."""
    o1 = _orient(ax, ay, bx, by, ux, uy)
    o2 = _orient(ax, ay, bx, by, vx, vy)
    if o1 == 0 and o2 == 0:  # collinear: overlap along ab beyond a single endpoint?
        dx, dy = bx - ax, by - ay
        tu = (ux - ax) * dx + (uy - ay) * dy
        tv = (vx - ax) * dx + (vy - ay) * dy
        lo, hi = max(min(tu, tv), 0.0), min(max(tu, tv), dx * dx + dy * dy)
        return lo < hi or (lo == hi and 0.0 < lo < dx * dx + dy * dy)
    o3 = _orient(ux, uy, vx, vy, ax, ay)
    o4 = _orient(ux, uy, vx, vy, bx, by)
    if o1 * o2 > 0 or o3 * o4 > 0:
        return False
    if o1 == 0:
        px, py = ux, uy
    elif o2 == 0:
        px, py = vx, vy
    else:  # they touch at a or b, or cross properly
        return o3 != 0 and o4 != 0
    return not ((px == ax and py == ay) or (px == bx and py == by))


@njit(cache=True)
def _chord_blocked(grid, s, i, j, n):
    """True if chord i..j of the ring starting at global vertex ``s`` meets the boundary of its
    polygon anywhere except its end points and the sub-chain it replaces.

    Walks the grid cells along the chord column by column; each edge is listed in every cell
    its bounding box overlaps, so a shared point lies in a cell the walk visits (the chord's
    y-range per column is widened by a rounding margin).
    """
    gx, gy, nxt, ring_start, poly_of, cell_start, cell_edges, origin, dims = grid
    ga, gb = s + i % n, s + j % n
    ax, ay, bx, by = gx[ga], gy[ga], gx[gb], gy[gb]
    x0, y0, size = origin[0], origin[1], origin[2]
    ncx, ncy = dims[0], dims[1]
    poly = poly_of[ga]
    c0 = min(int((min(ax, bx) - x0) / size), ncx - 1)
    c1 = min(int((max(ax, bx) - x0) / size), ncx - 1)
    for cx in range(c0, c1 + 1):
        # y-range of the chord over this column
        xl, xr = x0 + cx * size, x0 + (cx + 1) * size
        if ax == bx:
            ylo, yhi = min(ay, by), max(ay, by)
        else:
            tl = min(max((xl - ax) / (bx - ax), 0.0), 1.0)
            tr = min(max((xr - ax) / (bx - ax), 0.0), 1.0)
            ya, yb = ay + tl * (by - ay), ay + tr * (by - ay)
            ylo, yhi = min(ya, yb), max(ya, yb)
        margin = 1e-9 * (size + abs(ylo) + abs(yhi))
        r0 = max(int((ylo - margin - y0) / size), 0)
        r1 = min(int((yhi + margin - y0) / size), ncy - 1)
        for cy in range(r0, r1 + 1):
            cell = cy * ncx + cx
            for t in range(cell_start[cell], cell_start[cell + 1]):
                e = cell_edges[t]
                if poly_of[e] != poly:
                    continue
                if ring_start[e] == s and (e - s - i) % n < j - i:
                    continue  # an edge of the replaced sub-chain
                f = nxt[e]
                if _meets_elsewhere(ax, ay, bx, by, gx[e], gy[e], gx[f], gy[f]):
                    return True
    return False


@njit(cache=True)
def _split(x, y, i, j, side, tol, grid, s):
    """Vertex at which chord i..j (indices taken mod n) must split, or -1 to accept the chord.

    The farthest vertex strictly on the free side wins; otherwise the vertex farthest from the
    chord segment on the obstacle side, if it is farther than ``tol`` or if the chord meets the
    polygon's boundary elsewhere. A chord of length zero (a loop back to the same point)
    always splits at its farthest vertex.
    """
    n = len(x)
    ia, ja = i % n, j % n
    ax, ay = x[ia], y[ia]
    dx, dy = x[ja] - ax, y[ja] - ay
    l2 = dx * dx + dy * dy
    best_free, k_free = 0.0, -1
    best_far, k_far = -1.0, -1
    for k in range(i + 1, j):
        kk = k % n
        px, py = x[kk] - ax, y[kk] - ay
        c = side * (dx * py - dy * px)
        if c > best_free:
            best_free, k_free = c, k
        if k_free >= 0:
            continue
        t = dx * px + dy * py
        if t <= 0.0:
            d2 = px * px + py * py
        elif t >= l2:
            qx, qy = px - dx, py - dy
            d2 = qx * qx + qy * qy
        else:
            d2 = c * c / l2
        if d2 > best_far:
            best_far, k_far = d2, k
    if k_free >= 0:
        return k_free
    if l2 == 0.0 or best_far > tol * tol or _chord_blocked(grid, s, i, j, n):
        return k_far
    return -1


@njit(cache=True)
def _chain(x, y, i, j, side, tol, keep, lo, hi, grid, s):
    """One-sided Douglas-Peucker on the chain i..j (unwrapped indices), marking kept vertices."""
    n = len(x)
    top = 0
    lo[0], hi[0] = i, j
    top = 1
    while top > 0:
        top -= 1
        a, b = lo[top], hi[top]
        if b - a < 2:
            continue
        k = _split(x, y, a, b, side, tol, grid, s)
        if k < 0:
            continue
        keep[k % n] = True
        lo[top], hi[top] = a, k
        lo[top + 1], hi[top + 1] = k, b
        top += 2


@njit(cache=True)
def _farthest(x, y, a):
    """Index of the vertex farthest from vertex ``a``."""
    best, k = -1.0, a
    for i in range(len(x)):
        d = (x[i] - x[a]) ** 2 + (y[i] - y[a]) ** 2
        if d > best:
            best, k = d, i
    return k


@njit(cache=True)
def _ring_pass(x, y, side, tol, forced, keep, lo, hi, grid, s):
    """Mark the vertices one ring keeps at ``tol``; returns how many it keeps.

    Anchors are the forced vertices; with fewer than two, the leftmost vertex and the vertex
    farthest from it are added, and each added anchor is dropped again afterwards when the
    chord over it passes the same one-sided test.
    """
    n = len(x)
    keep[:] = forced
    extra = np.full(2, -1, dtype=np.int64)
    n_forced = int(forced.sum())
    if n_forced == 0:
        a = 0
        for i in range(1, n):
            if x[i] < x[a] or (x[i] == x[a] and y[i] < y[a]):
                a = i
        extra[0] = a
        keep[a] = True
    first = np.flatnonzero(keep)[0]
    if n_forced < 2:
        b = _farthest(x, y, first)
        if not keep[b]:
            extra[1] = b
            keep[b] = True
    anchors = np.flatnonzero(keep)
    for t in range(len(anchors)):
        a = anchors[t]
        b = anchors[t + 1] if t + 1 < len(anchors) else anchors[0] + n
        _chain(x, y, a, b, side, tol, keep, lo, hi, grid, s)
    count = int(keep.sum())
    for a in extra:
        if a < 0 or count <= 3:
            continue
        u = a - 1
        while not keep[u % n]:
            u -= 1
        w = a + 1
        while not keep[w % n]:
            w += 1
        if u < 0:
            u, w = u + n, w + n
        if _split(x, y, u, w, side, tol, grid, s) < 0:
            keep[a] = False
            count -= 1
    return count


@njit(cache=True)
def _ring_keep(x, y, side, tol, forced, keep, lo, hi, grid, s):
    """Kept vertices of one ring; a ring that would fall below 3 vertices only loses collinear
    ones (a free sliver thinner than the tolerance stays as it is)."""
    if len(x) <= 3:
        keep[:] = True
        return
    if _ring_pass(x, y, side, tol, forced, keep, lo, hi, grid, s) < 3:
        _ring_pass(x, y, side, 0.0, forced, keep, lo, hi, grid, s)


@njit(cache=True)
def _signed_area2(x, y):
    """Twice the signed area of a ring (positive when counter-clockwise)."""
    n = len(x)
    s = 0.0
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        s += x[i] * y[j] - x[j] * y[i]
    return s


@njit(cache=True)
def _keep_rings(x, y, ring_off, is_shell, tols, active, forced, keep, grid):
    """Simplify every active ring in place of ``keep``; the free side is the polygon interior."""
    longest = 0
    for r in range(len(ring_off) - 1):
        longest = max(longest, ring_off[r + 1] - ring_off[r])
    lo = np.empty(longest + 2, dtype=np.int64)
    hi = np.empty(longest + 2, dtype=np.int64)
    for r in range(len(ring_off) - 1):
        if not active[r]:
            continue
        s, e = ring_off[r], ring_off[r + 1]
        ccw = _signed_area2(x[s:e], y[s:e]) > 0
        side = 1.0 if ccw == is_shell[r] else -1.0
        _ring_keep(x[s:e], y[s:e], side, tols[r], forced[s:e], keep[s:e], lo, hi, grid, s)


@njit(cache=True)
def _duplicates(xb, yb, group):
    """True where the same (x, y) bit pattern occurs more than once within the same group."""
    n = len(xb)
    size = 1
    while size < 2 * n:
        size *= 2
    table = np.full(size, -1, dtype=np.int64)
    dup = np.zeros(n, dtype=np.bool_)
    mask = np.uint64(size - 1)
    for i in range(n):
        # Integral coordinates have all-zero low mantissa bits: fold the high bits down.
        h = np.uint64(xb[i]) ^ (np.uint64(yb[i]) * np.uint64(0x9E3779B97F4A7C15))
        h ^= np.uint64(group[i]) * np.uint64(0xC2B2AE3D27D4EB4F)
        h ^= h >> np.uint64(32)
        h *= np.uint64(0xBF58476D1CE4E5B9)
        h ^= h >> np.uint64(29)
        slot = h & mask
        while True:
            j = table[slot]
            if j < 0:
                table[slot] = i
                break
            if xb[j] == xb[i] and yb[j] == yb[i] and group[j] == group[i]:
                dup[i] = True
                dup[j] = True
                break
            slot = (slot + np.uint64(1)) & mask
    return dup


@njit(cache=True)
def _assemble(x, y, ring_off, keep, rings):
    """Closed coordinates and ring offsets of the kept vertices of the selected rings."""
    total = 0
    for r in rings:
        total += keep[ring_off[r] : ring_off[r + 1]].sum() + 1
    out = np.empty((total, 2), dtype=np.float64)
    off = np.zeros(len(rings) + 1, dtype=np.int64)
    m = 0
    for t in range(len(rings)):
        r = rings[t]
        start = m
        for i in range(ring_off[r], ring_off[r + 1]):
            if keep[i]:
                out[m, 0], out[m, 1] = x[i], y[i]
                m += 1
        out[m] = out[start]
        m += 1
        off[t + 1] = m
    return out, off


@njit(cache=True)
def _box_cells(x, y, e, f, x0, y0, size, ncx, ncy):
    """Column and row ranges of the grid cells overlapped by the bounding box of edge e-f."""
    c0 = min(int((min(x[e], x[f]) - x0) / size), ncx - 1)
    c1 = min(int((max(x[e], x[f]) - x0) / size), ncx - 1)
    r0 = min(int((min(y[e], y[f]) - y0) / size), ncy - 1)
    r1 = min(int((max(y[e], y[f]) - y0) / size), ncy - 1)
    return c0, c1, r0, r1


@njit(cache=True)
def _bucket_edges(x, y, nxt, x0, y0, size, ncx, ncy):
    """CSR lists of the edges (by start vertex) whose bounding box overlaps each grid cell."""
    start = np.zeros(ncx * ncy + 1, dtype=np.int64)
    for e in range(len(x)):
        c0, c1, r0, r1 = _box_cells(x, y, e, nxt[e], x0, y0, size, ncx, ncy)
        for cy in range(r0, r1 + 1):
            for cx in range(c0, c1 + 1):
                start[cy * ncx + cx + 1] += 1
    start = np.cumsum(start)
    edges = np.empty(start[-1], dtype=np.int64)
    fill = start[:-1].copy()
    for e in range(len(x)):
        c0, c1, r0, r1 = _box_cells(x, y, e, nxt[e], x0, y0, size, ncx, ncy)
        for cy in range(r0, r1 + 1):
            for cx in range(c0, c1 + 1):
                edges[fill[cy * ncx + cx]] = e
                fill[cy * ncx + cx] += 1
    return start, edges


def _edge_grid(x: np.ndarray, y: np.ndarray, ring_off: np.ndarray, poly_of: np.ndarray) -> tuple:
    """Uniform grid over all boundary edges, about two edges per cell, for the chord tests."""
    n = len(x)
    ring_len = np.diff(ring_off)
    ring_start = np.repeat(ring_off[:-1], ring_len)
    nxt = np.arange(1, n + 1)
    nxt[ring_off[1:] - 1] = ring_off[:-1]
    x0, y0 = float(x.min()), float(y.min())
    w, h = float(x.max()) - x0, float(y.max()) - y0
    size = max(math.sqrt(max(w * h, w * w / n, h * h / n, 1e-300) / n), 1e-300)
    ncx, ncy = int(w / size) + 1, int(h / size) + 1
    start, edges = _bucket_edges(x, y, nxt, x0, y0, size, ncx, ncy)
    return (
        x,
        y,
        nxt,
        ring_start,
        poly_of,
        start,
        edges,
        np.array([x0, y0, size]),
        np.array([ncx, ncy], dtype=np.int64),
    )


def _exact(x: np.ndarray, y: np.ndarray) -> bool:
    """Whether the orientation tests are exact: integral coordinates below 2**25."""
    return all(np.all(v == np.round(v)) and np.abs(v).max() < 2**25 for v in (x, y))


def _check_tol(tol: float) -> float:
    return finite_nonnegative(tol, "simplification tolerance")


def _bits(v: np.ndarray) -> np.ndarray:
    """Coordinate bit patterns, with -0.0 folded onto 0.0 so equal values hash equally."""
    return np.ascontiguousarray(v + 0.0).view(np.int64)


def simplify_ring(ring: np.ndarray, tol: float, free_left: bool = True) -> np.ndarray:
    """Conservative simplification of one closed ring (n, 2), given without its closing point.

    Free space lies left of the walk when ``free_left``. Returns a subsequence of the vertices
    in which every dropped run lies on the obstacle side of, or on, its chord and within
    ``tol`` of it; vertices occurring twice are kept, and at least 3 vertices remain.
    """
    tol = _check_tol(tol)
    pts = np.asarray(ring, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise CdtError(f"ring must be an (n, 2) array of points, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise CdtError("ring has non-finite coordinates")
    x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    n = len(x)
    if n == 0:
        return pts.copy()
    group = np.zeros(n, dtype=np.int64)
    forced = _duplicates(_bits(x), _bits(y), group)
    keep = np.ones(n, dtype=bool)
    lo, hi = np.empty(n + 2, dtype=np.int64), np.empty(n + 2, dtype=np.int64)
    grid = _edge_grid(x, y, np.array([0, n]), group)
    _ring_keep(x, y, 1.0 if free_left else -1.0, tol, forced, keep, lo, hi, grid, 0)
    return pts[keep]


def _new_contacts(inp: shapely.Polygon, out: shapely.Polygon) -> bool:
    """True if two rings of ``out`` meet anywhere their counterparts in ``inp`` do not."""
    rings_in, rings_out = shapely.get_rings(inp), shapely.get_rings(out)
    left, right = shapely.STRtree(rings_out).query(rings_out, predicate="intersects")
    pair = left < right
    left, right = left[pair], right[pair]
    meet_in = shapely.intersection(rings_in[left], rings_in[right])
    meet_out = shapely.intersection(rings_out[left], rings_out[right])
    return not bool(np.all(shapely.equals(meet_in, meet_out)))


def _failures(inp: np.ndarray, out: np.ndarray, exact: bool) -> np.ndarray:
    """Mask of results that are invalid, not covered by their input, or touch themselves anew.

    With exact orientation tests no chord meets the input boundary outside its own notch, so
    chords neither cross nor touch anything new, and a valid result is covered by its input:
    only validity is tested (it catches a hole swallowed whole by a notch).
    """
    bad = ~shapely.is_valid(out)
    if exact:
        return bad
    bad |= ~shapely.covers(inp, out)
    holed = np.flatnonzero(~bad & (shapely.get_num_interior_rings(out) > 0))
    touching = holed[~shapely.is_simple(shapely.boundary(out[holed]))]
    for i in touching:
        bad[i] = _new_contacts(inp[i], out[i])
    return bad


def simplify_polygons(polygons: list[shapely.Polygon], tol: float) -> list[shapely.Polygon]:
    """Conservatively simplify every ring of every polygon (see the module docstring).

    Each result is a valid polygon covered by its input, with the same holes, whose rings meet
    only where the input's rings meet and whose boundary is within ``tol`` of the input's.
    A polygon whose result fails is retried with the tolerance halved, at most
    ``MAX_HALVINGS`` times, and is otherwise returned unchanged.
    """
    tol = _check_tol(tol)
    polys = np.asarray(list(polygons), dtype=object)
    if len(polys) == 0:
        return []
    if not np.all(shapely.get_type_id(polys) == shapely.GeometryType.POLYGON):
        raise CdtError("simplify_polygons takes polygons only")
    _, closed, (ring_off, poly_off) = shapely.to_ragged_array(polys)
    if not np.all(np.isfinite(closed)):
        raise CdtError("polygon has non-finite coordinates")
    n_rings = len(ring_off) - 1
    is_open = np.ones(len(closed), dtype=bool)
    is_open[ring_off[1:] - 1] = False
    x, y = np.ascontiguousarray(closed[is_open, 0]), np.ascontiguousarray(closed[is_open, 1])
    ring_off = ring_off - np.arange(n_rings + 1)
    ring_owner = np.repeat(np.arange(len(polys)), np.diff(poly_off))
    is_shell = np.zeros(n_rings, dtype=bool)
    is_shell[poly_off[:-1]] = True
    poly_of = np.repeat(ring_owner, np.diff(ring_off))
    forced = _duplicates(_bits(x), _bits(y), poly_of)
    grid = _edge_grid(x, y, ring_off, poly_of)
    exact = _exact(x, y)

    result = polys.copy()
    keep = np.ones(len(x), dtype=bool)
    pending = np.arange(len(polys))
    for level in range(MAX_HALVINGS + 1 if tol > 0 else 1):
        if len(pending) == 0:
            break
        active = np.isin(ring_owner, pending)
        tols = np.full(n_rings, tol / 2**level)
        _keep_rings(x, y, ring_off, is_shell, tols, active, forced, keep, grid)
        rings = np.flatnonzero(active)
        coords, r_off = _assemble(x, y, ring_off, keep, rings)
        p_off = np.searchsorted(rings, poly_off[np.append(pending, pending[-1] + 1)])
        out = shapely.from_ragged_array(shapely.GeometryType.POLYGON, coords, (r_off, p_off))
        bad = _failures(polys[pending], out, exact)
        result[pending[~bad]] = out[~bad]
        pending = pending[bad]
    return list(result)
