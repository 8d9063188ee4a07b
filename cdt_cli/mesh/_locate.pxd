# Point location, compiled: declared here so that GetGoal's GoalEvaluator (planning/_getgoal.pxd) extends
# it and the distance field tests cells with the very same predicate.

# CellLocator.holds: where a point is with respect to one cell
cdef enum:
    OUTSIDE = 0
    ON_BOUNDARY = 1
    INSIDE = 2


cdef class CellLocator:
    """The locator's bucket grid and cell edges (see cdt_cli/mesh/locate.py)."""
    cdef double ox, oy, size
    cdef Py_ssize_t nx, ny
    cdef const long long[::1] bucket_ptr
    cdef const int[::1] bucket_cells
    cdef const long long[::1] cell_ptr
    cdef const double[:, ::1] edge_xy
    cdef const int[::1] edge_across

    cdef Py_ssize_t bucket(self, double x, double y) noexcept nogil
    cdef int holds(self, Py_ssize_t cell, double x, double y) noexcept nogil
    cdef bint sees(self, Py_ssize_t cell, double x, double y, double rx, double ry) noexcept nogil
