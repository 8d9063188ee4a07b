"""One-sided Douglas-Peucker over every ring, with exact chord tests (see ``simplify``).

The chord tests look up boundary edges in a uniform grid (``bucket_edges``); ``keep_rings``
marks the vertices each ring keeps. Bool arrays are passed as uint8 views.
"""

import numpy as np

from libc.math cimport fabs

from cdt_cli.geometry._predicates cimport orient
from cdt_cli.geometry import tolerances as _tol

cdef double SIMPLIFY_BUCKET_MARGIN = _tol.SIMPLIFY_BUCKET_MARGIN
cdef double MACHINE_EPS = _tol.MACHINE_EPS


cdef struct Grid:
    # Boundary vertices (global index), the next vertex of each edge's ring, the first
    # vertex of its ring and its polygon; the edges overlapping each cell (CSR).
    const double* gx
    const double* gy
    const long long* nxt
    const long long* ring_start
    const long long* poly_of
    const long long* cell_start
    const long long* cell_edges
    double x0, y0, size
    long long ncx, ncy


cdef struct Ring:
    # One ring being simplified: its vertices (local index 0 .. n - 1, global s + local), the
    # side its free space is on (1 left, -1 right), which vertices it must keep, which it
    # keeps (the output), the work stacks of its chains and the polygon's edge grid.
    const double* x
    const double* y
    long long n
    long long s
    double side
    const unsigned char* forced
    unsigned char* keep
    long long* lo
    long long* hi
    const Grid* g


cdef inline long long _mod(long long a, long long n) noexcept nogil:
    """a mod n in [0, n), also for negative a (C's % truncates)."""
    cdef long long r = a % n
    return r + n if r < 0 else r


cdef Grid _grid(tuple grid):
    """The C view of the tuple ``simplify._edge_grid`` builds (its arrays outlive the call)."""
    cdef const double[::1] gx = grid[0], gy = grid[1], origin = grid[7]
    cdef const long long[::1] nxt = grid[2], ring_start = grid[3], poly_of = grid[4]
    cdef const long long[::1] cell_start = grid[5], cell_edges = grid[6], dims = grid[8]
    cdef Grid g
    g.gx, g.gy = &gx[0], &gy[0]
    g.nxt, g.ring_start, g.poly_of = &nxt[0], &ring_start[0], &poly_of[0]
    g.cell_start, g.cell_edges = &cell_start[0], &cell_edges[0]
    g.x0, g.y0, g.size = origin[0], origin[1], origin[2]
    g.ncx, g.ncy = dims[0], dims[1]
    return g


cdef inline bint _meets_elsewhere(
    double ax, double ay, double bx, double by, double ux, double uy, double vx, double vy
) noexcept nogil:
    """True if segments ab and uv share a point other than a or b."""
    cdef int o1 = orient(ax, ay, bx, by, ux, uy)
    cdef int o2 = orient(ax, ay, bx, by, vx, vy)
    cdef int o3, o4
    cdef double dx, dy, tu, tv, lo, hi, l2, px, py
    if o1 == 0 and o2 == 0:  # collinear: overlap along ab beyond a single endpoint?
        dx, dy = bx - ax, by - ay
        tu = (ux - ax) * dx + (uy - ay) * dy
        tv = (vx - ax) * dx + (vy - ay) * dy
        l2 = dx * dx + dy * dy
        lo, hi = max(min(tu, tv), 0.0), min(max(tu, tv), l2)
        return lo < hi or (lo == hi and 0.0 < lo < l2)
    o3 = orient(ux, uy, vx, vy, ax, ay)
    o4 = orient(ux, uy, vx, vy, bx, by)
    if o1 * o2 > 0 or o3 * o4 > 0:
        return False
    if o1 == 0:
        px, py = ux, uy
    elif o2 == 0:
        px, py = vx, vy
    else:  # they touch at a or b, or cross properly
        return o3 != 0 and o4 != 0
    return not ((px == ax and py == ay) or (px == bx and py == by))


cdef bint _chord_blocked(
    const Grid* g, long long s, long long i, long long j, long long n
) noexcept nogil:
    """True if chord i..j of the ring starting at global vertex ``s`` meets the boundary of its
    polygon anywhere except its end points and the sub-chain it replaces.

    Walks the grid cells along the chord column by column; each edge is listed in every cell
    its bounding box overlaps, so a shared point lies in a cell the walk visits (the chord's
    y-range per column is widened by a rounding margin).
    """
    cdef long long ga = s + i % n, gb = s + j % n
    cdef double ax = g.gx[ga], ay = g.gy[ga], bx = g.gx[gb], by = g.gy[gb]
    cdef double x0 = g.x0, y0 = g.y0, size = g.size
    cdef double xl, xr, tl, tr, ya, yb, ylo, yhi, margin
    cdef long long ncx = g.ncx, ncy = g.ncy, poly = g.poly_of[ga]
    cdef long long c0, c1, r0, r1, cx, cy, cell, t, e, f
    c0 = min(<long long>((min(ax, bx) - x0) / size), ncx - 1)
    c1 = min(<long long>((max(ax, bx) - x0) / size), ncx - 1)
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
        margin = SIMPLIFY_BUCKET_MARGIN * (size + abs(ylo) + abs(yhi))
        r0 = max(<long long>((ylo - margin - y0) / size), 0)
        r1 = min(<long long>((yhi + margin - y0) / size), ncy - 1)
        for cy in range(r0, r1 + 1):
            cell = cy * ncx + cx
            for t in range(g.cell_start[cell], g.cell_start[cell + 1]):
                e = g.cell_edges[t]
                if g.poly_of[e] != poly:
                    continue
                if g.ring_start[e] == s and _mod(e - s - i, n) < j - i:
                    continue  # an edge of the replaced sub-chain
                f = g.nxt[e]
                if _meets_elsewhere(ax, ay, bx, by, g.gx[e], g.gy[e], g.gx[f], g.gy[f]):
                    return True
    return False


cdef long long _split(const Ring* r, long long i, long long j, double tol) noexcept nogil:
    """Vertex at which chord i..j (indices taken mod n) must split, or -1 to accept the chord.

    The farthest vertex strictly on the free side wins; otherwise the vertex farthest from the
    chord segment on the obstacle side, if it is farther than ``tol`` or if the chord meets the
    polygon's boundary elsewhere. A chord of length zero (a loop back to the same point)
    always splits at its farthest vertex.
    """
    cdef const double* x = r.x
    cdef const double* y = r.y
    cdef double side = r.side
    cdef long long n = r.n, ia = i % n, ja = j % n, k, kk, k_free = -1, k_far = -1
    cdef double ax = x[ia], ay = y[ia]
    cdef double dx = x[ja] - ax, dy = y[ja] - ay
    cdef double l2 = dx * dx + dy * dy
    cdef double best_free = 0.0, best_far = -1.0, px, py, c, t, d2, qx, qy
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
    if l2 == 0.0 or best_far > tol * tol or _chord_blocked(r.g, r.s, i, j, n):
        return k_far
    return -1


cdef void _chain(const Ring* r, long long i, long long j, double tol) noexcept nogil:
    """One-sided Douglas-Peucker on the chain i..j (unwrapped indices), marking kept vertices."""
    cdef long long top = 1, a, b, k
    cdef long long* lo = r.lo
    cdef long long* hi = r.hi
    lo[0], hi[0] = i, j
    while top > 0:
        top -= 1
        a, b = lo[top], hi[top]
        if b - a < 2:
            continue
        k = _split(r, a, b, tol)
        if k < 0:
            continue
        r.keep[k % r.n] = True
        lo[top], hi[top] = a, k
        lo[top + 1], hi[top + 1] = k, b
        top += 2


cdef long long _farthest(const Ring* r, long long a) noexcept nogil:
    """Index of the vertex farthest from vertex ``a``."""
    cdef double best = -1.0, d, ex, ey
    cdef long long k = a, i
    for i in range(r.n):
        ex, ey = r.x[i] - r.x[a], r.y[i] - r.y[a]
        d = ex * ex + ey * ey
        if d > best:
            best, k = d, i
    return k


cdef long long _ring_pass(const Ring* r, double tol) noexcept nogil:
    """Mark the vertices one ring keeps at ``tol``; returns how many it keeps.

    Anchors are the forced vertices; with fewer than two, the leftmost vertex and the vertex
    farthest from it are added, and each added anchor is dropped again afterwards when the
    chord over it passes the same one-sided test.
    """
    cdef long long extra[2]
    cdef const double* x = r.x
    cdef const double* y = r.y
    cdef const unsigned char* forced = r.forced
    cdef unsigned char* keep = r.keep
    cdef long long n = r.n, n_forced = 0, count = 0, i, a, b, first, u, w, t
    extra[0] = extra[1] = -1
    for i in range(n):
        keep[i] = forced[i]
        n_forced += forced[i] != 0
    if n_forced == 0:
        a = 0
        for i in range(1, n):
            if x[i] < x[a] or (x[i] == x[a] and y[i] < y[a]):
                a = i
        extra[0] = a
        keep[a] = True
    first = 0
    while not keep[first]:
        first += 1
    if n_forced < 2:
        b = _farthest(r, first)
        if not keep[b]:
            extra[1] = b
            keep[b] = True
    # Chain from each anchor to the next: a chain only marks vertices strictly between its
    # two anchors, so the next kept vertex after an anchor is the next anchor.
    a = first
    while True:
        b = a + 1
        while b < first + n and not keep[b % n]:
            b += 1
        _chain(r, a, b, tol)
        if b >= first + n:
            break
        a = b
    for i in range(n):
        count += keep[i] != 0
    for t in range(2):
        a = extra[t]
        if a < 0 or count <= 3:
            continue
        u = a - 1
        while not keep[_mod(u, n)]:
            u -= 1
        w = a + 1
        while not keep[w % n]:
            w += 1
        if u < 0:
            u, w = u + n, w + n
        if _split(r, u, w, tol) < 0:
            keep[a] = False
            count -= 1
    return count


cdef void _ring_keep(const Ring* r, double tol) noexcept nogil:
    """Kept vertices of one ring; a ring that would fall below 3 vertices only loses collinear
    ones (a free sliver thinner than the tolerance stays as it is)."""
    cdef long long i
    if r.n <= 3:
        for i in range(r.n):
            r.keep[i] = True
        return
    if _ring_pass(r, tol) < 3:
        _ring_pass(r, 0.0)


cdef double _signed_area2(const double* x, const double* y, long long n) noexcept nogil:
    """Twice the signed area of a ring (positive when counter-clockwise)."""
    cdef double s = 0.0
    cdef long long i, j
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        s += x[i] * y[j] - x[j] * y[i]
    return s


def keep_ring(
    const double[::1] x,
    const double[::1] y,
    double side,
    double tol,
    const unsigned char[::1] forced,
    unsigned char[::1] keep,
    tuple grid,
):
    """Mark in ``keep`` the vertices one ring keeps (``grid`` from ``simplify._edge_grid``);
    free space is on the left of the walk for ``side`` = 1, on the right for -1."""
    cdef long long n = x.shape[0]
    cdef Grid g = _grid(grid)
    cdef long long[::1] lo = np.empty(n + 2, dtype=np.int64)
    cdef long long[::1] hi = np.empty(n + 2, dtype=np.int64)
    cdef Ring r = Ring(&x[0], &y[0], n, 0, side, &forced[0], &keep[0], &lo[0], &hi[0], &g)
    with nogil:
        _ring_keep(&r, tol)


def keep_rings(
    const double[::1] x,
    const double[::1] y,
    const long long[::1] ring_off,
    const unsigned char[::1] is_shell,
    const double[::1] tols,
    const unsigned char[::1] active,
    const unsigned char[::1] forced,
    unsigned char[::1] keep,
    tuple grid,
):
    """Simplify every active ring in place of ``keep``; the free side is the polygon interior."""
    cdef long long n_rings = ring_off.shape[0] - 1, longest = 0, r, s, e
    cdef Ring ring
    cdef bint ccw
    cdef double side
    cdef Grid g = _grid(grid)
    for r in range(n_rings):
        longest = max(longest, ring_off[r + 1] - ring_off[r])
    cdef long long[::1] lo = np.empty(longest + 2, dtype=np.int64)
    cdef long long[::1] hi = np.empty(longest + 2, dtype=np.int64)
    with nogil:
        for r in range(n_rings):
            if not active[r]:
                continue
            s, e = ring_off[r], ring_off[r + 1]
            ccw = _signed_area2(&x[s], &y[s], e - s) > 0
            side = 1.0 if ccw == (is_shell[r] != 0) else -1.0
            ring = Ring(&x[s], &y[s], e - s, s, side, &forced[s], &keep[s], &lo[0], &hi[0], &g)
            _ring_keep(&ring, tols[r])


def duplicates(const long long[::1] xb, const long long[::1] yb, const long long[::1] group):
    """True (uint8) where the same (x, y) bit pattern occurs more than once within a group."""
    cdef long long n = xb.shape[0], size = 1, i, j
    while size < 2 * n:
        size *= 2
    table_a = np.full(size, -1, dtype=np.int64)
    dup_a = np.zeros(n, dtype=np.uint8)
    cdef long long[::1] table = table_a
    cdef unsigned char[::1] dup = dup_a
    cdef unsigned long long mask = size - 1, h, slot
    with nogil:
        for i in range(n):
            # Integral coordinates have all-zero low mantissa bits: fold the high bits down.
            h = <unsigned long long>xb[i] ^ (
                <unsigned long long>yb[i] * <unsigned long long>0x9E3779B97F4A7C15
            )
            h ^= <unsigned long long>group[i] * <unsigned long long>0xC2B2AE3D27D4EB4F
            h ^= h >> 32
            h *= <unsigned long long>0xBF58476D1CE4E5B9
            h ^= h >> 29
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
                slot = (slot + 1) & mask
    return dup_a


def assemble(
    const double[::1] x,
    const double[::1] y,
    const long long[::1] ring_off,
    const unsigned char[::1] keep,
    const long long[::1] rings,
):
    """Closed coordinates and ring offsets of the kept vertices of the selected rings."""
    cdef long long total = 0, m = 0, t, r, i, start
    for t in range(rings.shape[0]):
        r = rings[t]
        for i in range(ring_off[r], ring_off[r + 1]):
            total += keep[i] != 0
        total += 1
    out_a = np.empty((total, 2), dtype=np.float64)
    off_a = np.zeros(rings.shape[0] + 1, dtype=np.int64)
    cdef double[:, ::1] out = out_a
    cdef long long[::1] off = off_a
    with nogil:
        for t in range(rings.shape[0]):
            r = rings[t]
            start = m
            for i in range(ring_off[r], ring_off[r + 1]):
                if keep[i]:
                    out[m, 0], out[m, 1] = x[i], y[i]
                    m += 1
            out[m, 0], out[m, 1] = out[start, 0], out[start, 1]
            m += 1
            off[t + 1] = m
    return out_a, off_a


cdef inline void _box_cells(
    const double[::1] x,
    const double[::1] y,
    long long e,
    long long f,
    double x0,
    double y0,
    double size,
    long long ncx,
    long long ncy,
    long long* box,
) noexcept nogil:
    """Column and row ranges (c0, c1, r0, r1) of the grid cells overlapped by the bounding box
    of edge e-f."""
    box[0] = min(<long long>((min(x[e], x[f]) - x0) / size), ncx - 1)
    box[1] = min(<long long>((max(x[e], x[f]) - x0) / size), ncx - 1)
    box[2] = min(<long long>((min(y[e], y[f]) - y0) / size), ncy - 1)
    box[3] = min(<long long>((max(y[e], y[f]) - y0) / size), ncy - 1)


def bucket_edges(
    const double[::1] x,
    const double[::1] y,
    const long long[::1] nxt,
    double x0,
    double y0,
    double size,
    long long ncx,
    long long ncy,
):
    """CSR lists of the edges (by start vertex) whose bounding box overlaps each grid cell."""
    cdef long long n = x.shape[0], e, cx, cy, cell
    cdef long long box[4]
    start_a = np.zeros(ncx * ncy + 1, dtype=np.int64)
    cdef long long[::1] start = start_a
    with nogil:
        for e in range(n):
            _box_cells(x, y, e, nxt[e], x0, y0, size, ncx, ncy, box)
            for cy in range(box[2], box[3] + 1):
                for cx in range(box[0], box[1] + 1):
                    start[cy * ncx + cx + 1] += 1
        for cell in range(ncx * ncy):
            start[cell + 1] += start[cell]
    edges_a = np.empty(start[ncx * ncy], dtype=np.int64)
    fill_a = start_a[: ncx * ncy].copy()
    cdef long long[::1] edges = edges_a, fill = fill_a
    with nogil:
        for e in range(n):
            _box_cells(x, y, e, nxt[e], x0, y0, size, ncx, ncy, box)
            for cy in range(box[2], box[3] + 1):
                for cx in range(box[0], box[1] + 1):
                    cell = cy * ncx + cx
                    edges[fill[cell]] = e
                    fill[cell] += 1
    return start_a, edges_a


def ring_areas2(const double[:, ::1] coords, const long long[::1] off):
    """Twice the signed area of each closed ring coords[off[r]:off[r + 1]] (shoelace,
    relative to the ring's first point) and a bound on its rounding error."""
    cdef long long n_rings = off.shape[0] - 1, r, i
    area_a = np.empty(n_rings, dtype=np.float64)
    err_a = np.empty(n_rings, dtype=np.float64)
    cdef double[::1] area = area_a, err = err_a
    cdef double x0, y0, ax, ay, bx, by, s, t
    with nogil:
        for r in range(n_rings):
            x0, y0 = coords[off[r], 0], coords[off[r], 1]
            s = 0.0
            t = 0.0
            for i in range(off[r], off[r + 1] - 1):
                ax, ay = coords[i, 0] - x0, coords[i, 1] - y0
                bx, by = coords[i + 1, 0] - x0, coords[i + 1, 1] - y0
                s += ax * by - bx * ay
                t += fabs(ax * by) + fabs(bx * ay) + fabs(ax) + fabs(ay)
            area[r] = s
            # every rounding (differences, products, sums) is within 2**-53 of its result
            err[r] = 4.0 * (off[r + 1] - off[r] + 2) * MACHINE_EPS * t
    return area_a, err_a


def interior_points(
    const double[:, ::1] coords, const long long[::1] off, const long long[::1] rings
):
    """A point strictly inside each selected closed ring, with a flag (uint8 1) where rounding
    could have put it on or outside the ring (then the caller decides otherwise).

    The point is the midpoint of the leftmost interval inside the ring on the horizontal line
    halfway between the ring's lowest vertex y and the next higher one: the line meets no
    vertex, and left of its first crossing is outside, so up to the second crossing is inside.
    """
    cdef long long n = rings.shape[0], t, r, i, lo, hi
    px_a = np.empty(n, dtype=np.float64)
    py_a = np.empty(n, dtype=np.float64)
    unsure_a = np.zeros(n, dtype=np.uint8)
    cdef double[::1] px = px_a, py = py_a
    cdef unsigned char[::1] unsure = unsure_a
    cdef double y_min, y_next, ys, ax, ay, bx, by, xc, x1, x2, big, inf = float("inf")
    with nogil:
        for t in range(n):
            r = rings[t]
            lo, hi = off[r], off[r + 1] - 1  # open ring: points lo .. hi - 1
            y_min = inf
            big = 0.0
            for i in range(lo, hi):
                y_min = min(y_min, coords[i, 1])
                big = max(big, max(fabs(coords[i, 0]), fabs(coords[i, 1])))
            y_next = inf
            for i in range(lo, hi):
                if coords[i, 1] > y_min:
                    y_next = min(y_next, coords[i, 1])
            ys = 0.5 * (y_min + y_next)
            x1 = x2 = inf
            for i in range(lo, hi):
                ax, ay = coords[i, 0], coords[i, 1]
                bx, by = coords[i + 1, 0], coords[i + 1, 1]
                if (ay < ys) == (by < ys):
                    continue
                xc = ax if ax == bx else ax + (ys - ay) * (bx - ax) / (by - ay)
                if xc < x1:
                    x1, x2 = xc, x1
                elif xc < x2:
                    x2 = xc
            px[t], py[t] = 0.5 * (x1 + x2), ys
            # crossings are exact on vertical edges, else within a few ulps of ``big``
            unsure[t] = not (
                y_next < inf and x2 < inf and x2 - x1 > 64.0 * MACHINE_EPS * big
                and ys > y_min and ys < y_next
            )
    return px_a, py_a, unsure_a
