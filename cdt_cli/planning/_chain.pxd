# A root chain's lengths, summed as its traced path is drawn: SetInit (_setinit.pyx), the
# point-to-point search (_point_to_point.pyx) and the path tracer (_getgoal.pyx) share these.
#
# A traced path drops a waypoint that lies exactly on the segment between its neighbours
# (``on_segment``). Several corners along one wall line are such waypoints, and which of them a
# root chain passes is a tie that the order of offers decides. Summed through them, a length
# rounds differently from the same length summed straight past them; so every g is summed
# over the chain's kept waypoints only: from a root's *anchor* (the last kept waypoint before
# it), not from the root itself, where the root is dropped. Then a g depends only on the path
# that is drawn, whichever roots reached it and in which order.

from libc.math cimport sqrt

from cdt_cli.geometry._predicates cimport orient


cdef inline bint on_segment(
    double ax, double ay, double px, double py, double bx, double by
) noexcept nogil:
    """Whether p lies on the closed segment a-b (exactly), a and b distinct (the box first: it
    is cheaper than the orientation test and rules most points out)."""
    if ax == bx and ay == by:
        return False
    if not (min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)):
        return False
    return orient(ax, ay, bx, by, px, py) == 0


cdef inline double segment(double ax, double ay, double bx, double by) noexcept nogil:
    """A segment's length, as every reported length sums it (sqrt of the squared sum: hypot's
    care for overflow costs 4x, and local-frame coordinates are far from it)."""
    cdef double dx = bx - ax, dy = by - ay
    return sqrt(dx * dx + dy * dy)


cdef inline double chained(
    const double* xy, const double* g, long long a, long long r, long long v, double nd,
    long long* anchor,
) noexcept nogil:
    """g at corner v through settled root r whose anchor is a, given nd = g[r] + |v - r|
    (``xy`` x y interleaved, ``g`` the roots' distances): from a, straight past r, when r lies
    exactly on the segment a-v (then v's anchor, written to ``anchor``, is a), else nd (v's
    anchor is r)."""
    if a != r and on_segment(
        xy[2 * a], xy[2 * a + 1], xy[2 * r], xy[2 * r + 1], xy[2 * v], xy[2 * v + 1]
    ):
        anchor[0] = a
        return g[a] + segment(xy[2 * a], xy[2 * a + 1], xy[2 * v], xy[2 * v + 1])
    anchor[0] = r
    return nd


cdef inline bint bends_at(const double* c, double px, double py) noexcept nogil:
    """Whether entry (px, py) of candidate row ``c`` (``_getgoal.pxd``) is an end of its J
    other than the root itself: the one entry where the path may turn."""
    return ((px == c[3] and py == c[4]) or (px == c[5] and py == c[6])) and not (
        px == c[0] and py == c[1]
    )


cdef inline double drawn_length(
    const double* xy, const int* parent, Py_ssize_t n_roots, const double* g, long long q,
    double fx, double fy, const double* c, double x, double y, double px, double py, double v,
) noexcept nogil:
    """Length v of an answer from root q (its parent at (fx, fy), NaN for none) by candidate
    row ``c`` (``_getgoal.pxd``) to goal (x, y), entering J at (px, py), summed as the path is
    drawn: straight to the goal where the entry is an end of J exactly on the segment from q
    to the goal (no turn there, so the drawn path omits it); from q's anchor where the drawn
    path passes q straight (q lies exactly on the segment from its parent to the next
    waypoint: the entry where it turns, else the goal). Two candidates whose roots lie on one
    wall line give one path, and so one length, whichever of them wins. The walk up to the
    anchor (``xy``, ``parent``, ``g`` the roots') stops after ``n_roots`` steps (parent links
    from a corrupt file may cycle)."""
    cdef double nx = x, ny = y
    cdef bint straight = False
    cdef long long a, b
    cdef Py_ssize_t steps = 0
    if bends_at(c, px, py):
        if on_segment(c[0], c[1], px, py, x, y):
            straight = True
        else:
            nx, ny = px, py
    if fx != fx or not on_segment(fx, fy, c[0], c[1], nx, ny):
        return c[2] + segment(c[0], c[1], x, y) if straight else v
    # q's anchor: up the chain past every root on the segment from the one before it to q
    a = parent[q]
    b = parent[a]
    while b >= 0 and steps < n_roots and on_segment(
        xy[2 * b], xy[2 * b + 1], xy[2 * a], xy[2 * a + 1], xy[2 * q], xy[2 * q + 1]
    ):
        a = b
        b = parent[a]
        steps += 1
    v = g[a] + segment(xy[2 * a], xy[2 * a + 1], nx, ny)
    if nx != x or ny != y:
        v += segment(nx, ny, x, y)
    return v
