# GetGoal's closed form, compiled: declared here so that other kernels (the distance field)
# evaluate the very same formula.

from libc.math cimport fabs, hypot, sqrt

from cpython.object cimport PyObject

cimport numpy as cnp

from cdt_cli.geometry._predicates cimport orient
from cdt_cli.planning._chain cimport bends_at, drawn_length
from cdt_cli.mesh._locate cimport CellLocator

# A candidate entering the goal's cell at an end of its interval J (a bent path) is ranked as if
# this much longer (relative), so that among candidates tied to rounding the one whose straight
# segment crosses its J wins: a bend at an interval's end that only rounding separates from a
# straight path (a ray grazing an occluding corner, two pieces meeting where the ray crosses)
# would put the returned path a rounding error off the true one.
# The same value as ``geometry.tolerances.CLAMP_PENALTY`` (a C constant, so that every kernel
# inlines it; tests/test_tolerances.py checks the two agree).
cdef extern from *:
    """
    #define CDT_CLAMP (1.0 + 1e-12)
    #define CDT_NEAR_PARALLEL 1e-12
    #define CDT_SHADOW_BAND 1e-8
    #define CDT_TURN_SIN 1e-12
    """
    const double CLAMP "CDT_CLAMP"
    # how near an end of J a straight path's entry has to be for ``seen`` to walk it
    const double SHADOW_BAND "CDT_SHADOW_BAND"
    # |sin| of a turn at a crossover below which a traced path goes straight on
    const double TURN_SIN "CDT_TURN_SIN"
    # sin^2 of the angle between r -> x and J below which ``closed_form`` does not intersect
    # the two lines (a relative error of eps / sin in where they meet) but averages
    const double NEAR_PARALLEL "CDT_NEAR_PARALLEL"


cdef inline void fill_row(
    double* c, double rx, double ry, double g, double ax, double ay, double bx, double by
) noexcept nogil:
    """One candidate row (see Candidates.kernel_rows): what does not depend on the goal."""
    cdef double dx = bx - ax, dy = by - ay
    cdef double dd = dx * dx + dy * dy
    c[0], c[1], c[2], c[3], c[4], c[5], c[6] = rx, ry, g, ax, ay, bx, by
    c[7], c[8] = dx, dy
    c[9] = 1.0 / dd if dd > 0 else 0.0
    c[10] = dx * (ry - ay) - dy * (rx - ax)


cdef inline double straight(double g, double rx, double ry, double x, double y) noexcept nogil:
    """g + |r - x|: a candidate whose path leaves root r straight for the goal x (as
    ``closed_form`` ranks one, and as the search ranks a corner or the start of the goal's
    cell without building a row)."""
    cdef double ex = x - rx, ey = y - ry
    return g + sqrt(ex * ex + ey * ey)


cdef inline double closed_form(
    const double* c, double x, double y, double* qx, double* qy, double* pen
) noexcept nogil:
    """g + min over p in J of |r - p| + |p - x| for candidate row ``c`` and goal (x, y):
    reflect x across J's line when it is on r's side, meet r -> x' with the line (the
    projections' average where the two are nearly parallel) and clamp to J. Writes the entry
    point p and the rank penalty (CLAMP at an end of J)."""
    cdef double xa = x - c[3], ya = y - c[4]
    cdef double sx = c[7] * ya - c[8] * xa
    cdef double kk = 2.0 * sx * c[9] if c[10] * sx > 0 else 0.0
    cdef double rax = c[0] - c[3], ray = c[1] - c[4]
    cdef double wx = xa + kk * c[8] - rax
    cdef double wy = ya - kk * c[7] - ray
    cdef double den = c[7] * wy - c[8] * wx
    cdef double dr, dg, t, px, py, ex, ey, fx, fy
    if den * den * c[9] > NEAR_PARALLEL * (wx * wx + wy * wy):  # c[9]: 1 / |J|^2
        t = (rax * wy - ray * wx) / den  # where r -> x (x reflected) crosses J's line
    else:
        # r -> x runs along J's line (both a rounding from it, say), and where the two lines
        # meet is noise (it clamped a straight path to J's end): the same point as the
        # average of the projections of r and x onto the line, each weighted by the other's
        # distance from it, which is well conditioned and does not depend on the side
        # rounding put x on
        dr, dg = fabs(c[10]), fabs(sx)
        t = xa * c[7] + ya * c[8]  # x's projection, times |J|^2
        if dr + dg > 0.0:
            t = (rax * c[7] + ray * c[8]) * dg + t * dr
            t /= (dr + dg) * (c[7] * c[7] + c[8] * c[8])
        else:
            t *= c[9]
    if 0.0 < t < 1.0:
        px = c[3] + t * c[7]
        py = c[4] + t * c[8]
        pen[0] = 1.0
    elif t <= 0.0:
        px, py, pen[0] = c[3], c[4], CLAMP
    else:
        px, py, pen[0] = c[5], c[6], CLAMP
    if px == c[0] and py == c[1]:
        # J's end is the root itself (a reflex corner in its own cell): no bend at J, the path
        # leaves a corner straight, so it is not ranked behind (a sliver piece of an earlier
        # root a rounding error from that corner would win the tie and cut the corner)
        pen[0] = 1.0
    qx[0] = px
    qy[0] = py
    if pen[0] == 1.0 and kk == 0.0:
        # straight from the root through J: g + |r - x|, which does not depend on where J was
        # cut (so several sources give the minimum of single ones, bit for bit) and is the
        # traced path's own length (g sums its segments alike)
        return straight(c[2], c[0], c[1], x, y)
    ex = px - c[0]
    ey = py - c[1]
    fx = x - px
    fy = y - py
    return c[2] + sqrt(ex * ex + ey * ey) + sqrt(fx * fx + fy * fy)


cdef inline bint into_obstacle(
    const double* c, const double* side, double x, double y, double qx, double qy
) noexcept nogil:
    """Whether candidate row ``c``'s path to goal (x, y), entering J at (qx, qy), leaves its
    root into the root's own obstacle, decided exactly.

    ``side``: the root's neighbours a, b along its boundary ring (ax, ay, bx, by; NaN for a
    start, which has no obstacle). Free space is on the left of a -> r -> b, so the obstacle's
    corner at r is the points right of both edges. The first point after r is the entry when
    it is an end of J (where the path may bend), else the goal (the entry then lies on the
    straight segment). A goal a rounding error behind r's edge, on a cutline that r sees
    nearly edge-on, is reached straight through the obstacle's corner by the closed form; the
    corner's own candidate, tied to rounding, reaches it round the edge."""
    cdef double px = x, py = y
    if side[0] != side[0]:
        return False
    if bends_at(c, qx, qy):
        px, py = qx, qy
    return (
        orient(side[0], side[1], c[0], c[1], px, py) < 0
        and orient(c[0], c[1], side[2], side[3], px, py) < 0
    )


cdef inline bint near_end(
    const double* c, double x, double y, double qx, double qy
) noexcept nogil:
    """Whether candidate row ``c``'s entry (qx, qy) for goal (x, y) is within SHADOW_BAND of
    an end of its J, relative to J's, the path's and the coordinates' extent (L1): where a
    computed end of J could be a rounding off the shadow ray it stands for."""
    cdef double band = SHADOW_BAND * (
        fabs(c[7]) + fabs(c[8]) + fabs(x - c[0]) + fabs(y - c[1]) + fabs(c[3]) + fabs(c[4])
    )
    return (
        fabs(qx - c[3]) + fabs(qy - c[4]) <= band or fabs(qx - c[5]) + fabs(qy - c[6]) <= band
    )


cdef inline bint slight_turn(
    double lx, double ly, double gx, double gy, double vx, double vy
) noexcept nogil:
    """Whether the turn last -> v -> goal is below rounding (``TURN_SIN``): where v is a
    crossover of two envelope pieces in open free space, the traced path drops it
    (``is_turn``), so the path drawn is last -> goal."""
    cdef double cross = (lx - vx) * (gy - vy) - (ly - vy) * (gx - vx)
    return fabs(cross) <= TURN_SIN * hypot(lx - vx, ly - vy) * hypot(gx - vx, gy - vy)


cdef inline bint corner_of(CellLocator cells, Py_ssize_t cell, double x, double y) noexcept nogil:
    """Whether (x, y) is one of the cell's corners (exactly)."""
    cdef Py_ssize_t e
    for e in range(cells.cell_ptr[cell], cells.cell_ptr[cell + 1]):
        if cells.edge_xy[e, 0] == x and cells.edge_xy[e, 1] == y:
            return True
    return False


cdef inline bint seen(
    CellLocator cells, Py_ssize_t cell, const double* c, double x, double y, double qx,
    double qy,
) noexcept nogil:
    """Whether candidate row ``c``'s path to goal (x, y) in ``cell``, entering J at (qx, qy),
    leaves its root on a segment that stays in the free space, as the path is drawn: from the
    root to the goal (a straight entry, or a bend at a crossover slight enough to be dropped:
    an end of J inside a cutline can be a shadow ray's, not a crossover), else to the bend.
    Walked exactly through the cells (``CellLocator.sees``) where the entry is ``near_end``,
    else so by construction. A J of one point is a corner or the start of the goal's own
    convex cell."""
    cdef double px = x, py = y
    if c[7] == 0.0 and c[8] == 0.0:
        return True
    if bends_at(c, qx, qy):
        if corner_of(cells, cell, qx, qy) or not slight_turn(c[0], c[1], x, y, qx, qy):
            px, py = qx, qy
    elif not near_end(c, x, y, qx, qy):
        return True
    return cells.sees(cell, px, py, c[0], c[1])


cdef inline bint answers(
    CellLocator cells, Py_ssize_t cell, const double* c, const double* side, double x,
    double y, double qx, double qy,
) noexcept nogil:
    """Whether candidate row ``c`` (its root's ``side``) may answer goal (x, y) in ``cell``,
    entering J at (qx, qy): its path neither leaves the root into the root's own obstacle
    (``into_obstacle``) nor is unseen (``seen``). Asked of a cell's winner only: both are exact
    tests, the first often of a point within rounding of a line (an interval ending on the
    extension of its root's edge), so asking each candidate that leads for a moment cost a
    third of GetGoal's instructions on the bundled cluttered map."""
    return not into_obstacle(c, side, x, y, qx, qy) and seen(cells, cell, c, x, y, qx, qy)


cdef enum:
    N_FIELDS = 7  # GoalResult's fields
    # winners one cell's answer turns down (each a tie to rounding) before it ranks the cell
    # once more asking ``answers`` of every candidate that leads
    MAX_UNSEEN = 8


cdef class UserResults:
    """A compiled answer's ends in the map's frame (see _getgoal.pyx)."""
    cdef object result_type, float64
    cdef Py_ssize_t offset[N_FIELDS]  # where each of GoalResult's slots lies in an instance
    cdef double ox, oy, sx, sy, unit
    cdef bint identity, planar

    cdef bint local(self, p, double* x, double* y, double* lx, double* ly) except -1
    cdef object found(self, goal, double x, double y, cnp.ndarray local, double length)
    cdef object unreachable(self, goal, double x, double y)
    cdef object result(self, goal, double x, double y, reached, distance, path, local)
    cdef bint number(self, v, double* out) except -1


cdef Py_ssize_t trace_into(
    const double* xy, const int* parent, Py_ssize_t n_roots, Py_ssize_t root, const double* c,
    double gx, double gy, double vx, double vy, corners, double* out,
) except -1


cdef object traced(
    const double* xy, const int* parent, Py_ssize_t n_roots, Py_ssize_t root, const double* c,
    double gx, double gy, double vx, double vy, corners, double* work,
)


cdef class GoalEvaluator(CellLocator):
    """CellLocator plus the per-cell candidate columns of one SetInit (see cdt_cli/planning/getgoal.py)."""
    cdef const long long[::1] cand_ptr
    cdef const double[:, ::1] c  # (M, 11) candidate rows: Candidates.kernel_rows
    # (M, 6) each row's root's ring neighbours (into_obstacle) and parent (drawn_length)
    cdef const double[:, ::1] side
    cdef const int[::1] cand_root  # each row's root
    cdef const double[:, ::1] root_xy  # the roots' coordinates, parents and g: the chain that
    cdef const int[::1] parent  # ``_chain.drawn_length`` sums a length along
    cdef const double[::1] g

    cdef void best_in_cell(
        self, Py_ssize_t cell, double x, double y,
        double* key, double* length, long long* row, double* qx, double* qy,
    ) noexcept nogil
    cdef void best(
        self, double x, double y, double* length, long long* row, double* qx, double* qy
    ) noexcept nogil


cdef inline double drawn(
    GoalEvaluator p, long long row, double x, double y, double qx, double qy, double length
) noexcept nogil:
    """The best candidate's ``length`` summed as its path is drawn (``drawn_length``: the rows
    of ``side`` hold each root's parent beside its ring neighbours), for ``best`` and the
    distance field alike."""
    return drawn_length(
        &p.root_xy[0, 0], &p.parent[0], p.parent.shape[0], &p.g[0], p.cand_root[row],
        p.side[row, 4], p.side[row, 5], &p.c[row, 0], x, y, qx, qy, length,
    )
