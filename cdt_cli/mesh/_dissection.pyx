"""The convex dissection's loops (see ``cdt_cli.mesh.dissection``): noding, tracing, face cycles,
Hertel-Mehlhorn's merge and the authors' nearest visible vertex.

Every orientation test is the exact one of ``predicates.pxd``, so a vertex a hair off a wall,
a diagonal whose removal leaves an angle of exactly 180 degrees or a cut grazing a corner is
decided on the floats as they are, never by rounding.
"""

from libc.math cimport atan2, fabs, floor, fmod, INFINITY

from cdt_cli.geometry._predicates cimport orient

from cdt_cli.geometry import tolerances as _tol

cdef double CUT_ANGLE = _tol.CUT_ANGLE
cdef double TWO_PI = 6.283185307179586  # 2 * numpy.pi, rounded as numpy rounds it


cdef inline Py_ssize_t _cell(double v, double o, double size, Py_ssize_t n) noexcept nogil:
    """Grid column (or row) of coordinate ``v``, clamped to the grid: numpy's
    ``floor((v - o) / size)`` of the Python caller, so both place a vertex alike."""
    cdef double f = floor((v - o) / size)
    if f < 0:
        return 0
    if f > n - 1:
        return n - 1
    return <Py_ssize_t>f


cdef Py_ssize_t _touch_cells(
    const double[:, ::1] xy,
    const long long[::1] bucket_ptr,
    const long long[::1] bucket_items,
    Py_ssize_t base,
    Py_ssize_t stride,
    Py_ssize_t i0,
    Py_ssize_t i1,
    Py_ssize_t e,
    double ax, double ay, double bx, double by,
    long long[::1] seg_out,
    long long[::1] pt_out,
    Py_ssize_t found,
) noexcept nogil:
    """Scan buckets base + i * stride, i in i0..i1 (part of a grid row or column), for vertices
    exactly inside edge a-b; returns the updated pair count."""
    cdef double x0 = min(ax, bx), x1 = max(ax, bx), y0 = min(ay, by), y1 = max(ay, by)
    cdef double px, py
    cdef Py_ssize_t i, k, cell
    cdef long long p
    for i in range(i0, i1 + 1):
        cell = base + i * stride
        for k in range(bucket_ptr[cell], bucket_ptr[cell + 1]):
            p = bucket_items[k]
            px, py = xy[p, 0], xy[p, 1]
            if px < x0 or px > x1 or py < y0 or py > y1:
                continue
            if (px == ax and py == ay) or (px == bx and py == by):
                continue
            if orient(ax, ay, bx, by, px, py) == 0:
                if found < seg_out.shape[0]:
                    seg_out[found] = e
                    pt_out[found] = p
                found += 1
    return found


def touching(
    const double[:, ::1] xy,
    const long long[::1] nxt,
    double ox,
    double oy,
    double size,
    Py_ssize_t nx,
    Py_ssize_t ny,
    const long long[::1] bucket_ptr,
    const long long[::1] bucket_items,
    long long[::1] seg_out,
    long long[::1] pt_out,
) -> int:
    """(edge, vertex) pairs where a vertex lies exactly inside an edge, in edge order.

    Vertices are bucketed in a grid of ``nx`` x ``ny`` squares of side ``size`` from (ox, oy)
    (CSR, row-major). Each edge scans only the buckets along it: per grid line it crosses (rows
    for a steep edge, columns for a flat one), the buckets its span there covers, widened by
    one each side against rounding; so the work is the edge's length in buckets, not its box.
    Writes at most ``len(seg_out)`` pairs and returns how many there are (call again with room
    for all).
    """
    cdef Py_ssize_t e, line, l0, l1, c0, c1, lo_c, hi_c, n_along, n_cross, line_step, stride
    cdef Py_ssize_t found = 0
    cdef double ax, ay, bx, by, pa, pb, qa, qb, o_along, o_cross, slope, u0, u1, v0, v1
    with nogil:
        for e in range(xy.shape[0]):
            ax, ay = xy[e, 0], xy[e, 1]
            bx, by = xy[nxt[e], 0], xy[nxt[e], 1]
            # walk the grid lines along the edge's longer axis (p), each over the cross-axis
            # (q) buckets the edge spans in that line
            if fabs(by - ay) >= fabs(bx - ax):  # steep: rows
                pa, pb, qa, qb, o_along, o_cross = ay, by, ax, bx, oy, ox
                n_along, n_cross, line_step, stride = ny, nx, nx, 1
            else:  # flat: columns
                pa, pb, qa, qb, o_along, o_cross = ax, bx, ay, by, ox, oy
                n_along, n_cross, line_step, stride = nx, ny, 1, nx
            slope = (qb - qa) / (pb - pa) if pb != pa else 0.0
            l0, l1 = _cell(min(pa, pb), o_along, size, n_along), _cell(max(pa, pb), o_along, size, n_along)
            c0, c1 = _cell(min(qa, qb), o_cross, size, n_cross), _cell(max(qa, qb), o_cross, size, n_cross)
            for line in range(l0, l1 + 1):
                u0 = max(min(pa, pb), o_along + line * size)
                u1 = min(max(pa, pb), o_along + (line + 1) * size)
                v0, v1 = qa + (u0 - pa) * slope, qa + (u1 - pa) * slope
                lo_c = max(c0, _cell(min(v0, v1), o_cross, size, n_cross) - 1)
                hi_c = min(c1, _cell(max(v0, v1), o_cross, size, n_cross) + 1)
                found = _touch_cells(
                    xy, bucket_ptr, bucket_items, line * line_step, stride, lo_c, hi_c,
                    e, ax, ay, bx, by, seg_out, pt_out, found,
                )
    return found


def turn_into(
    const double[:, ::1] pts,
    const long long[::1] nxt,
    const long long[::1] vid,
    const long long[::1] by_vid,
    const long long[::1] vptr,
    const long long[::1] arriving,
    long long[::1] succ,
):
    """Successor edge of each ``arriving`` edge (``succ`` holds ``nxt`` on entry): at a point
    with several outgoing edges, the first one clockwise from the way back, which keeps free
    space on the left."""
    cdef Py_ssize_t i, k
    cdef long long e, v, o, best
    cdef double back, cw, best_cw
    with nogil:
        for i in range(arriving.shape[0]):
            e = arriving[i]
            v = vid[nxt[e]]
            back = atan2(pts[e, 1] - pts[nxt[e], 1], pts[e, 0] - pts[nxt[e], 0])
            best, best_cw = -1, 10.0
            for k in range(vptr[v], vptr[v + 1]):
                o = by_vid[k]
                cw = back - atan2(pts[nxt[o], 1] - pts[o, 1], pts[nxt[o], 0] - pts[o, 0])
                cw = fmod(cw, TWO_PI)  # Python's %: the sign of the divisor
                if cw < 0:
                    cw += TWO_PI
                if cw <= 0:
                    cw += TWO_PI
                if cw < best_cw:
                    best, best_cw = o, cw
            succ[e] = best


def cycles(
    const long long[::1] succ,
    const unsigned char[::1] alive,
    long long[::1] cycle,
    long long[::1] ptr,
    long long[::1] order,
) -> int:
    """Cycles of the permutation ``succ`` over the alive elements, in CSR form: ``cycle`` (-1
    on entry) gets each element's cycle, ``ptr`` (room for n + 1) the cycle starts in
    ``order``; returns the number of cycles."""
    cdef Py_ssize_t n = succ.shape[0], s, k = 0, c = 0
    cdef long long e
    with nogil:
        ptr[0] = 0
        for s in range(n):
            if not alive[s] or cycle[s] >= 0:
                continue
            e = s
            while cycle[e] < 0:
                cycle[e] = c
                order[k] = e
                k += 1
                e = succ[e]
            c += 1
            ptr[c] = k
    return c


cdef inline bint _stays_convex(
    const double[:, ::1] xy,
    const long long[::1] origin,
    long long[::1] nxt,
    long long[::1] prv,
    long long e,
    long long f,
) noexcept nogil:
    """Whether dropping diagonal e (twin f) leaves the merged face convex at origin(e): the turn
    a -> v -> c is left or straight on (c beyond v, not back towards a: at a Steiner point of
    two cells a full turn is collinear too), decided exactly."""
    cdef long long a = origin[prv[e]], v = origin[e], c = origin[nxt[nxt[f]]]
    cdef int s = orient(xy[a, 0], xy[a, 1], xy[v, 0], xy[v, 1], xy[c, 0], xy[c, 1])
    if s != 0:
        return s > 0
    return _onward(xy[a, 0], xy[v, 0], xy[c, 0]) or _onward(xy[a, 1], xy[v, 1], xy[c, 1])


cdef inline bint _onward(double a, double v, double c) noexcept nogil:
    """Whether a < v < c or a > v > c (exact on floats)."""
    return (a < v and v < c) or (a > v and v > c)


def hm_merge(
    const double[:, ::1] xy,
    const long long[::1] origin,
    long long[::1] nxt,
    long long[::1] prv,
    const long long[::1] twin,
    const long long[::1] order,
    unsigned char[::1] alive,
):
    """Drop each diagonal (in ``order``) whose removal keeps both of its ends convex, relinking
    ``nxt``/``prv`` and clearing ``alive`` (all set on entry) for the dropped half-edges.

    Angles only grow as diagonals go, so one pass makes every remaining diagonal essential.
    """
    cdef Py_ssize_t i
    cdef long long h, t
    with nogil:
        for i in range(order.shape[0]):
            h = order[i]
            t = twin[h]
            if _stays_convex(xy, origin, nxt, prv, h, t) and _stays_convex(
                xy, origin, nxt, prv, t, h
            ):
                nxt[prv[h]] = nxt[t]
                prv[nxt[t]] = prv[h]
                nxt[prv[t]] = nxt[h]
                prv[nxt[h]] = prv[t]
                alive[h] = 0
                alive[t] = 0


cdef inline bint _same(double ax, double ay, double bx, double by) noexcept nogil:
    return ax == bx and ay == by


cdef bint _visible(
    const double[:, ::1] xy,
    double px, double py, double qx, double qy,
    const double[:, ::1] seg,
    Py_ssize_t n_seg,
) noexcept nogil:
    """Whether segment p-q (two corners) meets no corner and no boundary or cut in between
    (``seg`` rows: ax, ay, bx, by)."""
    cdef double lo_x = min(px, qx), hi_x = max(px, qx), lo_y = min(py, qy), hi_y = max(py, qy)
    cdef double rx, ry, ax, ay, bx, by
    cdef Py_ssize_t i
    for i in range(xy.shape[0]):
        rx, ry = xy[i, 0], xy[i, 1]
        if rx < lo_x or rx > hi_x or ry < lo_y or ry > hi_y:
            continue
        if orient(px, py, qx, qy, rx, ry) == 0 and not _same(rx, ry, px, py) and not _same(
            rx, ry, qx, qy
        ):
            return False
    for i in range(n_seg):
        ax, ay, bx, by = seg[i, 0], seg[i, 1], seg[i, 2], seg[i, 3]
        if max(ax, bx) < lo_x or min(ax, bx) > hi_x:
            continue
        if max(ay, by) < lo_y or min(ay, by) > hi_y:
            continue
        if (
            _same(ax, ay, px, py) or _same(ax, ay, qx, qy)
            or _same(bx, by, px, py) or _same(bx, by, qx, qy)
        ):
            continue  # overlap along it would put a corner on p-q, tested above
        if (
            orient(px, py, qx, qy, ax, ay) * orient(px, py, qx, qy, bx, by) <= 0
            and orient(ax, ay, bx, by, px, py) * orient(ax, ay, bx, by, qx, qy) <= 0
        ):
            return False
    return True


def wedge_candidates(
    const double[:, ::1] xy,
    const long long[::1] nxt,
    const long long[::1] prv,
    const unsigned char[::1] reflex,
    const long long[::1] comp,
    long long c,
    double lo,
    double hi,
    double[::1] dist,
):
    """``dist[u]``: squared distance from corner c to each corner u of its component strictly
    inside c's angle (lo, hi) whose own wedge the cut would enter (infinity for the others).

    Angles are measured counter-clockwise from c's outgoing wall.
    """
    cdef double eps = CUT_ANGLE
    cdef double px = xy[c, 0], py = xy[c, 1]
    cdef double e1x = xy[nxt[c], 0] - px, e1y = xy[nxt[c], 1] - py
    cdef double dx, dy, ang, qx, qy
    cdef Py_ssize_t u
    cdef bint s1, s2
    with nogil:
        for u in range(xy.shape[0]):
            dist[u] = INFINITY
            if comp[u] != comp[c]:
                continue
            qx, qy = xy[u, 0], xy[u, 1]
            dx, dy = qx - px, qy - py
            if dx == 0 and dy == 0:
                continue
            ang = atan2(e1x * dy - e1y * dx, e1x * dx + e1y * dy)
            if ang < 0:
                ang += TWO_PI
            if not (lo + eps < ang < hi - eps):
                continue
            # The cut must enter u's own wedge (at a pinch, only one copy qualifies).
            s1 = orient(qx, qy, xy[nxt[u], 0], xy[nxt[u], 1], px, py) > 0
            s2 = orient(qx, qy, px, py, xy[prv[u], 0], xy[prv[u], 1]) > 0
            if (s1 or s2) if reflex[u] else (s1 and s2):
                dist[u] = dx * dx + dy * dy


def first_visible(
    const double[:, ::1] xy,
    long long c,
    const long long[::1] by_dist,
    const double[::1] dist,
    const double[:, ::1] seg,
    Py_ssize_t n_seg,
) -> int:
    """The first corner of ``by_dist`` (finite ``dist`` first) that corner c sees; -1 if none."""
    cdef Py_ssize_t i
    cdef long long u, found = -1
    cdef double px = xy[c, 0], py = xy[c, 1]
    with nogil:
        for i in range(by_dist.shape[0]):
            u = by_dist[i]
            if dist[u] == INFINITY:
                break
            if _visible(xy, px, py, xy[u, 0], xy[u, 1], seg, n_seg):
                found = u
                break
    return found


def inside_triangles(
    const unsigned int[:, ::1] vertices,
    const unsigned int[:, ::1] neighbors,
    const unsigned char[:, ::1] walls,
    unsigned char[::1] keep,
    long long[::1] queue,
):
    """``keep[t]``: whether triangle t lies at odd wall depth (in free space), by a walk from
    the triangles at the super-triangle's vertices (ids 0-2, depth 0) that adds each crossed
    edge's ``walls`` (how many rings run along edge i = vertices i -> i + 1) to the depth.

    Even-odd, so islands inside holes are kept and a wall two rings share counts twice; the
    same rule as CDT's ``erase_outer_triangles_and_holes``, in one pass over the triangles.
    """
    cdef Py_ssize_t n = vertices.shape[0], t, head = 0, tail = 0
    cdef long long u, w
    cdef unsigned int none = 0xFFFFFFFFu  # CDT's "no neighbour"
    cdef int i
    with nogil:
        for t in range(n):
            keep[t] = 2  # not reached yet
            if vertices[t, 0] < 3 or vertices[t, 1] < 3 or vertices[t, 2] < 3:
                keep[t] = 0
                queue[tail] = t
                tail += 1
        while head < tail:
            u = queue[head]
            head += 1
            for i in range(3):
                if neighbors[u, i] == none:
                    continue
                w = neighbors[u, i]
                if keep[w] == 2:
                    keep[w] = keep[u] ^ (walls[u, i] & 1)
                    queue[tail] = w
                    tail += 1
        for t in range(n):
            if vertices[t, 0] < 3 or vertices[t, 1] < 3 or vertices[t, 2] < 3:
                keep[t] = 0


def wall_counts(
    const unsigned int[:, ::1] vertices,
    const long long[::1] out_ptr,
    const long long[::1] out_to,
    unsigned char[:, ::1] walls,
):
    """``walls[t, i]``: how many ring edges run along edge i (vertex i -> i + 1) of triangle
    t, either way. Triangle vertex v is coordinate id v - 3 (CDT's super-triangle comes first);
    the ring edges leaving coordinate id a are ``out_to[out_ptr[a]:out_ptr[a + 1]]``."""
    cdef Py_ssize_t t, k
    cdef long long a, b
    cdef int i, count
    with nogil:
        for t in range(vertices.shape[0]):
            for i in range(3):
                a = <long long>vertices[t, i] - 3
                b = <long long>vertices[t, (i + 1) % 3] - 3
                count = 0
                if a >= 0 and b >= 0:
                    for k in range(out_ptr[a], out_ptr[a + 1]):
                        count += out_to[k] == b
                    for k in range(out_ptr[b], out_ptr[b + 1]):
                        count += out_to[k] == a
                walls[t, i] = count
