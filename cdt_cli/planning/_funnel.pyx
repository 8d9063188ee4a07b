"""The funnel of ``planning.homotopy``, compiled: the search for alternatives runs it for every
sample point of every walk it ranks. Points are (x, y) tuples of floats, every turn is decided
by the exact ``orient`` (``geometry/_predicates.pxd``).

The rules that make it exact on degenerate input: a side still at the apex (after a turn, or
when the apex is a portal's end) has no direction, so a new end is then tested only against
the other side; a new end exactly on a side's ray does not widen the funnel; one exactly on
the opposite side's ray is a turn there only when it lies beyond it (else the string passes
straight through it), so a portal end collinear with the apex never makes a turn that wraps
nothing.
"""

from libc.math cimport sqrt

from cdt_cli.geometry._predicates cimport orient


cdef inline int _orient(tuple a, tuple b, tuple c):
    return orient(a[0], a[1], b[0], b[1], c[0], c[1])


cdef inline bint _inside(tuple apex, tuple side, tuple p, int sign):
    """p does not cross the funnel's ``side`` (sign -1: right of the left side's ray, +1:
    left of the right side's ray); exactly on the ray, only when not beyond ``side``."""
    if side == apex or p == apex or p == side:
        return True
    cdef int s = _orient(apex, side, p)
    if s != 0:
        return s == sign
    cdef int k = 0 if side[0] != apex[0] else 1
    cdef double sk = side[k], ak = apex[k], pk = p[k]
    return pk <= sk if sk > ak else pk >= sk


def advance(tuple gates, tuple state, tuple tail=()):
    """Read the gates ``gates + tail`` from ``state``'s next one into the funnel state
    (turns, apex gate, left end, its gate, right end, its gate, next gate); a new state."""
    cdef tuple turns = state[0]
    cdef Py_ssize_t apex_i = state[1], left_i = state[3], right_i = state[5], i = state[6]
    cdef tuple left = state[2], right = state[4]
    cdef Py_ssize_t n = len(gates), total = n + len(tail)
    cdef list path = list(turns)
    cdef tuple apex = path[len(path) - 1], pl, pr, gate
    cdef object turn
    cdef Py_ssize_t turn_i
    cdef bint turned
    while i < total:
        gate = gates[i] if i < n else tail[i - n]
        pl = gate[0]
        pr = gate[1]
        turned = False
        if pr == right or right == apex or _orient(apex, right, pr) >= 0:
            if _inside(apex, left, pr, -1):
                right, right_i = pr, i
            else:
                turn, turn_i, turned = left, left_i, True
        if not turned and (pl == left or left == apex or _orient(apex, left, pl) <= 0):
            if _inside(apex, right, pl, 1):
                left, left_i = pl, i
            else:
                turn, turn_i, turned = right, right_i, True
        if not turned:
            i += 1
            continue
        apex, apex_i = turn, turn_i
        path.append(apex)
        left = right = apex
        left_i = right_i = apex_i
        i = apex_i + 1
    return tuple(path), apex_i, left, left_i, right, right_i, i


def polyline_length(pts) -> float:
    """Segment lengths sqrt(dx^2 + dy^2) summed from the first point: the formula of SetInit's
    root distances and GetGoal's closed form, so equal paths have equal lengths bit for bit."""
    cdef double total = 0.0, ax, ay, bx, by, dx, dy
    cdef Py_ssize_t k
    if len(pts) < 2:
        return 0.0
    ax, ay = pts[0]
    for k in range(1, len(pts)):
        bx, by = pts[k]
        dx = bx - ax
        dy = by - ay
        total += sqrt(dx * dx + dy * dy)
        ax, ay = bx, by
    return total
