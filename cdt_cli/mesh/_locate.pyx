"""Point location, compiled: whether a point is in a convex cell's closure, decided exactly.

``CellLocator.holds`` applies the exact orientation test (``geometry/_predicates.pxd``) to
every edge of a cell, so a point on a wall, cutline or corner belongs to every cell it touches
and a point a hair inside an obstacle to none. GetGoal's ``GoalEvaluator``
(``planning/_getgoal.pyx``) extends it.
"""

from libc.math cimport floor, isfinite

from cdt_cli.geometry._predicates cimport orient


cdef class CellLocator:
    def __init__(
        self,
        const double[::1] origin,
        double size,
        Py_ssize_t nx,
        Py_ssize_t ny,
        const long long[::1] bucket_ptr,
        const int[::1] bucket_cells,
        const long long[::1] cell_ptr,
        const double[:, ::1] edge_xy,
        const int[::1] edge_across,
    ):
        self.ox, self.oy, self.size = origin[0], origin[1], size
        self.nx, self.ny = nx, ny
        self.bucket_ptr, self.bucket_cells = bucket_ptr, bucket_cells
        self.cell_ptr, self.edge_xy, self.edge_across = cell_ptr, edge_xy, edge_across

    cdef Py_ssize_t bucket(self, double x, double y) noexcept nogil:
        """The grid bucket of (x, y), clamped to the grid; -1 for a point more than a bucket
        off the grid, which no cell holds (the grid covers every cell), so that a point far
        off the map (a --window 1e100 wide) costs no exact test against the border cells."""
        cdef double fi = floor((x - self.ox) / self.size)
        cdef double fj = floor((y - self.oy) / self.size)
        if not (-1.0 <= fi <= <double>self.nx and -1.0 <= fj <= <double>self.ny):
            return -1
        fi = min(max(fi, 0.0), <double>(self.nx - 1))
        fj = min(max(fj, 0.0), <double>(self.ny - 1))
        return <Py_ssize_t>fj * self.nx + <Py_ssize_t>fi

    cdef int holds(self, Py_ssize_t cell, double x, double y) noexcept nogil:
        """OUTSIDE, ON_BOUNDARY (in the closure, on an edge's line) or INSIDE (strictly).

        A point strictly inside one cell is in no other cell's closure (cells only share
        boundaries), so a caller can stop looking at INSIDE."""
        cdef Py_ssize_t e
        cdef int s, where = INSIDE
        for e in range(self.cell_ptr[cell], self.cell_ptr[cell + 1]):
            s = orient(
                self.edge_xy[e, 0], self.edge_xy[e, 1], self.edge_xy[e, 2], self.edge_xy[e, 3],
                x, y,
            )
            if s < 0:
                return OUTSIDE
            if s == 0:
                where = ON_BOUNDARY
        return where

    cdef bint sees(self, Py_ssize_t cell, double x, double y, double rx, double ry) noexcept nogil:
        """Whether the segment from (x, y), held by ``cell``, to (rx, ry) stays in the free
        space, decided exactly: it is walked from cell to cell through the cutlines it crosses
        (the edge it leaves a convex cell by has its first end strictly right of x -> r and its
        second strictly left), and it is not seen where it leaves one through a wall. A walk
        that reaches a cell holding r, or runs exactly through a corner (a touch, which no
        rounding error makes), sees it."""
        cdef Py_ssize_t e, out, steps
        cdef int sa, sb
        cdef const double* p
        for steps in range(self.cell_ptr.shape[0]):
            if self.holds(cell, rx, ry) != OUTSIDE:
                return True
            out = -1
            for e in range(self.cell_ptr[cell], self.cell_ptr[cell + 1]):
                p = &self.edge_xy[e, 0]
                sa = orient(x, y, rx, ry, p[0], p[1])
                sb = orient(x, y, rx, ry, p[2], p[3])
                if sa < 0 and sb > 0:
                    out = e
                    break
                if (sa == 0 and sb > 0) or (sa < 0 and sb == 0):
                    return True
            if out < 0 or self.edge_across[out] < 0:
                return out < 0  # (no way out: a point not in the cell, nothing to decide)
            cell = self.edge_across[out]
        return True

    def segment_seen(self, Py_ssize_t cell, double x, double y, double rx, double ry) -> bool:
        """``sees``, for tests."""
        return self.sees(cell, x, y, rx, ry)

    def locate_one(self, double x, double y) -> list:
        """Every cell holding the point, in bucket order ([] for none, or a non-finite point)."""
        cdef list found = []
        cdef Py_ssize_t b, k
        cdef int where
        if not (isfinite(x) and isfinite(y)):
            return found
        b = self.bucket(x, y)
        if b < 0:
            return found
        for k in range(self.bucket_ptr[b], self.bucket_ptr[b + 1]):
            where = self.holds(self.bucket_cells[k], x, y)
            if where != OUTSIDE:
                found.append(self.bucket_cells[k])
                if where == INSIDE:
                    break
        return found

    def locate(self, const double[:, ::1] pts, long long[::1] out):
        """``out[i]``: the first cell holding ``pts[i]`` (left as it is where none does)."""
        cdef Py_ssize_t i, b, k
        cdef double x, y
        for i in range(pts.shape[0]):
            x, y = pts[i, 0], pts[i, 1]
            if not (isfinite(x) and isfinite(y)):
                continue
            b = self.bucket(x, y)
            if b < 0:
                continue
            for k in range(self.bucket_ptr[b], self.bucket_ptr[b + 1]):
                if self.holds(self.bucket_cells[k], x, y) != OUTSIDE:
                    out[i] = self.bucket_cells[k]
                    break
