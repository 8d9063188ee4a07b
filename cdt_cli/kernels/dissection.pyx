"""The convex dissection's loops (see ``cdt_cli.dissection``): noding, tracing, face cycles,
Hertel-Mehlhorn's merge and the authors' nearest visible vertex.

Every orientation test is the exact one of ``predicates.pxd``, so a vertex a hair off a wall,
a diagonal whose removal leaves an angle of exactly 180 degrees or a cut grazing a corner is
decided on the floats as they are, never by rounding.
"""

from libc.math cimport atan2, fmod, INFINITY

from cdt_cli.kernels.predicates cimport orient

cdef double TWO_PI = 6.283185307179586  # 2 * numpy.pi, rounded as numpy rounds it


cdef inline Py_ssize_t _lower(const double[::1] s, double v) noexcept nogil:
    """First index with s[i] >= v (numpy.searchsorted side='left')."""
    cdef Py_ssize_t lo = 0, hi = s.shape[0], mid
    while lo < hi:
        mid = (lo + hi) >> 1
        if s[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


cdef inline Py_ssize_t _upper(const double[::1] s, double v) noexcept nogil:
    """First index with s[i] > v (numpy.searchsorted side='right')."""
    cdef Py_ssize_t lo = 0, hi = s.shape[0], mid
    while lo < hi:
        mid = (lo + hi) >> 1
        if s[mid] <= v:
            lo = mid + 1
        else:
            hi = mid
    return lo


def touching(
    const double[:, ::1] xy,
    const long long[::1] nxt,
    const long long[::1] by_x,
    const double[::1] xs,
    const long long[::1] by_y,
    const double[::1] ys,
    long long[::1] seg_out,
    long long[::1] pt_out,
) -> int:
    """(edge, vertex) pairs where a vertex lies exactly inside an edge, in edge order.

    Each edge scans the vertices within its x range or its y range, whichever holds fewer, so
    axis-parallel edges (most of a pixel map) see only vertices on their own line. Writes at
    most ``len(seg_out)`` pairs and returns how many there are (call again with room for all).
    """
    cdef Py_ssize_t e, k, lx, hx, ly, hy, lo, hi, found = 0, room = seg_out.shape[0]
    cdef long long p
    cdef const long long[::1] cand
    cdef double ax, ay, bx, by, x0, x1, y0, y1, px, py
    with nogil:
        for e in range(xy.shape[0]):
            ax, ay = xy[e, 0], xy[e, 1]
            bx, by = xy[nxt[e], 0], xy[nxt[e], 1]
            x0, x1, y0, y1 = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
            lx, hx = _lower(xs, x0), _upper(xs, x1)
            ly, hy = _lower(ys, y0), _upper(ys, y1)
            if hx - lx <= hy - ly:
                cand, lo, hi = by_x, lx, hx
            else:
                cand, lo, hi = by_y, ly, hy
            for k in range(lo, hi):
                p = cand[k]
                px, py = xy[p, 0], xy[p, 1]
                if px < x0 or px > x1 or py < y0 or py > y1:
                    continue
                if (px == ax and py == ay) or (px == bx and py == by):
                    continue
                if orient(ax, ay, bx, by, px, py) == 0:
                    if found < room:
                        seg_out[found] = e
                        pt_out[found] = p
                    found += 1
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
    a -> v -> c is left or straight, decided exactly."""
    cdef long long a = origin[prv[e]], v = origin[e], c = origin[nxt[nxt[f]]]
    return orient(xy[a, 0], xy[a, 1], xy[v, 0], xy[v, 1], xy[c, 0], xy[c, 1]) >= 0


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
    cdef double eps = 1e-12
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
