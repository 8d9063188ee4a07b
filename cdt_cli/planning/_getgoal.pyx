"""GetGoal's closed form: the one implementation, for one goal or millions.

``GoalEvaluator`` is the locator's ``CellLocator`` (``mesh/_locate.pyx``) plus one SetInit's
candidates. ``GoalEvaluator.best_in_cell`` is the closed form of ``cdt_cli.planning.getgoal``
over one cell's candidates:
every goal, single or batched, and every pixel of the distance field, goes through it.
"""

from libc.math cimport INFINITY, NAN, isfinite, sqrt

from cpython.exc cimport PyErr_CheckSignals

from cdt_cli.errors import CdtError
from cdt_cli.geometry._predicates cimport orient
from cdt_cli.mesh._locate cimport INSIDE, OUTSIDE, CellLocator

# Compiled loops over many goals check for Ctrl-C every this many (a few milliseconds of work).
cdef enum:
    SIGNAL_EVERY = 4096

#: ``CLAMP`` (``_getgoal.pxd``) for Python, where tests check it against
#: ``geometry.tolerances.CLAMP_PENALTY``.
CLAMP_FACTOR = CLAMP


cdef class GoalEvaluator(CellLocator):
    def __init__(
        self, cells_args: tuple, const long long[::1] cand_ptr, const double[:, ::1] rows
    ):
        """``rows``: ``Candidates.kernel_rows``, one row a candidate (its values share one or
        two cache lines, which is what goals scattered over a large map read at random)."""
        CellLocator.__init__(self, *cells_args)
        self.cand_ptr = cand_ptr
        self.c = rows

    cdef void best_in_cell(
        self, Py_ssize_t cell, double x, double y,
        double* key, double* length, long long* row, double* qx, double* qy,
    ) noexcept nogil:
        """Improve (key, length, row, q) with cell ``cell``'s candidates for goal (x, y).

        A candidate whose lower bound g + |r - x| cannot beat ``key`` is skipped; one entering
        at an end of J is ranked CLAMP behind (``key`` = length x penalty)."""
        cdef Py_ssize_t k
        cdef double ux, uy, px, py, pen, v, straight
        cdef const double* c
        for k in range(self.cand_ptr[cell], self.cand_ptr[cell + 1]):
            c = &self.c[k, 0]  # a pointer, not a memoryview: no reference counting per call
            ux = x - c[0]
            uy = y - c[1]
            straight = c[2] + sqrt(ux * ux + uy * uy)
            if straight >= key[0]:
                continue
            v = closed_form(c, x, y, &px, &py, &pen)
            if v * pen < key[0]:
                key[0] = v * pen
                length[0] = v
                row[0] = k
                qx[0] = px
                qy[0] = py

    cdef void best(
        self, double x, double y, double* length, long long* row, double* qx, double* qy
    ) noexcept nogil:
        """The best candidate over every cell holding (x, y): length inf, row -1 for none."""
        cdef double key = INFINITY
        cdef Py_ssize_t b, kb, cell
        cdef int where
        length[0], row[0], qx[0], qy[0] = INFINITY, -1, NAN, NAN
        if not (isfinite(x) and isfinite(y)):
            return
        b = self.bucket(x, y)
        if b < 0:
            return
        for kb in range(self.bucket_ptr[b], self.bucket_ptr[b + 1]):
            cell = self.bucket_cells[kb]
            where = self.holds(cell, x, y)
            if where != OUTSIDE:
                self.best_in_cell(cell, x, y, &key, length, row, qx, qy)
                if where == INSIDE:
                    return

    def answer_one(self, double x, double y) -> tuple:
        """(length, row, via x, via y) for one local goal; row -1 when nothing reaches it."""
        cdef double length, qx, qy
        cdef long long row
        self.best(x, y, &length, &row, &qx, &qy)
        return length, row, qx, qy

    def answer(
        self, const double[:, ::1] goals, double[::1] length, long long[::1] row,
        double[:, ::1] via,
    ):
        """``answer_one`` for every row of ``goals``, into the output arrays."""
        cdef Py_ssize_t i
        for i in range(goals.shape[0]):
            if i % SIGNAL_EVERY == 0:
                PyErr_CheckSignals()
            self.best(goals[i, 0], goals[i, 1], &length[i], &row[i], &via[i, 0], &via[i, 1])


def kernel_rows(const double[:, ::1] table):
    """(M, 11) rows for the closed form from (M, 7) candidate rows (rx, ry, g, ax, ay, bx, by),
    by ``fill_row``: the one formula the point-to-point search uses too."""
    import numpy as np

    out = np.empty((table.shape[0], 11))
    cdef double[:, ::1] o = out
    cdef Py_ssize_t k
    for k in range(table.shape[0]):
        fill_row(
            &o[k, 0], table[k, 0], table[k, 1], table[k, 2], table[k, 3], table[k, 4],
            table[k, 5], table[k, 6],
        )
    return out


def root_path(const double[:, ::1] root_xy, const int[::1] parent, Py_ssize_t root, list tail):
    """The waypoints start -> ... -> ``root`` (following ``parent``), then the points of
    ``tail``: the (k, 2) array of one answered goal's path (see getgoal.trace_path).

    A waypoint exactly on the segment between its neighbours (the exact orientation test says
    collinear, and it lies between them) is dropped: which of several corners along one wall
    line a root chain passes through is a tie that rounding decides, and the path is the same
    without them, so SetInit and the point-to-point search give the same waypoints.
    """
    import numpy as np

    cdef Py_ssize_t n = 0, r = root, i, k
    while r >= 0:
        n += 1
        if n > parent.shape[0]:
            raise CdtError("the shortest-path tree's parent links form a cycle")
        r = parent[r]
    out = np.empty((n + len(tail), 2))
    cdef double[:, ::1] o = out
    r = root
    for i in range(n - 1, -1, -1):
        o[i, 0], o[i, 1] = root_xy[r, 0], root_xy[r, 1]
        r = parent[r]
    for i in range(len(tail)):
        o[n + i, 0], o[n + i, 1] = tail[i][0], tail[i][1]
    k = 1
    for i in range(1, o.shape[0] - 1):
        if not on_segment(o[k - 1, 0], o[k - 1, 1], o[i, 0], o[i, 1], o[i + 1, 0], o[i + 1, 1]):
            o[k, 0], o[k, 1] = o[i, 0], o[i, 1]
            k += 1
    if o.shape[0] > 1:
        o[k, 0], o[k, 1] = o[o.shape[0] - 1, 0], o[o.shape[0] - 1, 1]
        k += 1
    return out[:k].copy() if k < o.shape[0] else out


cdef bint on_segment(
    double ax, double ay, double px, double py, double bx, double by
) noexcept:
    """Whether p lies on the closed segment a-b (exactly), a and b distinct."""
    if ax == bx and ay == by:
        return False
    if orient(ax, ay, bx, by, px, py) != 0:
        return False
    return min(ax, bx) <= px <= max(ax, bx) and min(ay, by) <= py <= max(ay, by)
