"""GetGoal's closed form: the one implementation, for one goal or millions.

``Planner`` is the locator's ``Cells`` (``mesh/_locate.pyx``) plus one SetInit's candidates.
``Planner.best_in_cell`` is the closed form of ``cdt_cli.planning.getgoal`` over one cell's candidates:
every goal, single or batched, and every pixel of the distance field, goes through it.
"""

from libc.math cimport INFINITY, NAN, isfinite, sqrt

from cpython.exc cimport PyErr_CheckSignals

from cdt_cli.errors import CdtError
from cdt_cli.mesh._locate cimport INSIDE, OUTSIDE, Cells

# Compiled loops over many goals check for Ctrl-C every this many (a few milliseconds of work).
cdef enum:
    SIGNAL_EVERY = 4096

# A candidate entering the goal's cell at an end of its interval J (a bent path) is ranked as if
# this much longer (relative), so that among candidates tied to rounding the one whose straight
# segment crosses its J wins: a bend at an interval's end that only rounding separates from a
# straight path (a ray grazing an occluding corner, two pieces meeting where the ray crosses)
# would put the returned path a rounding error off the true one.
cdef double CLAMP = 1.0 + 1e-12


cdef class Planner(Cells):
    def __init__(
        self, cells_args: tuple, const long long[::1] cand_ptr, const double[:, ::1] rows
    ):
        """``rows``: ``Candidates.kernel_rows``, one row a candidate (its values share one or
        two cache lines, which is what goals scattered over a large map read at random)."""
        Cells.__init__(self, *cells_args)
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
        cdef double ux, uy, xa, ya, sx, kk, rax, ray, wx, wy, den, t, px, py, pen
        cdef double ex, ey, fx, fy, v
        cdef const double* c
        for k in range(self.cand_ptr[cell], self.cand_ptr[cell + 1]):
            c = &self.c[k, 0]  # a pointer, not a memoryview: no reference counting per call
            ux = x - c[0]
            uy = y - c[1]
            if c[2] + sqrt(ux * ux + uy * uy) >= key[0]:
                continue
            xa = x - c[3]
            ya = y - c[4]
            sx = c[7] * ya - c[8] * xa
            kk = 2.0 * sx * c[9] if c[10] * sx > 0 else 0.0
            rax = c[0] - c[3]
            ray = c[1] - c[4]
            wx = xa + kk * c[8] - rax
            wy = ya - kk * c[7] - ray
            den = c[7] * wy - c[8] * wx
            if den != 0.0:
                t = (rax * wy - ray * wx) / den
            else:
                t = (xa * c[7] + ya * c[8]) * c[9]
            if 0.0 < t < 1.0:
                px = c[3] + t * c[7]
                py = c[4] + t * c[8]
                pen = 1.0
            elif t <= 0.0:
                px, py, pen = c[3], c[4], CLAMP
            else:
                px, py, pen = c[5], c[6], CLAMP
            ex = px - c[0]
            ey = py - c[1]
            fx = x - px
            fy = y - py
            v = c[2] + sqrt(ex * ex + ey * ey) + sqrt(fx * fx + fy * fy)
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


def root_path(const double[:, ::1] root_xy, const int[::1] parent, Py_ssize_t root, list tail):
    """The waypoints start -> ... -> ``root`` (following ``parent``), then the points of
    ``tail``: the (k, 2) array of one answered goal's path (see getgoal.trace_path).

    The walk is bounded by the number of roots: links that do not end (a cycle, which
    ``io/cdtinit.py`` refuses at load) are a CdtError, never an endless loop."""
    import numpy as np

    cdef Py_ssize_t n = 0, r = root, i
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
    return out
