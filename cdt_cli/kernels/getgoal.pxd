# Point location and GetGoal's closed form, compiled: declared here so that other kernels (the
# distance field) evaluate the very same formula.

# Cells.holds: where a point is with respect to one cell
cdef enum:
    OUTSIDE = 0
    ON_BOUNDARY = 1
    INSIDE = 2


cdef class Cells:
    """The locator's bucket grid and cell edges (see cdt_cli/locate.py)."""
    cdef double ox, oy, size
    cdef Py_ssize_t nx, ny
    cdef const long long[::1] bucket_ptr
    cdef const int[::1] bucket_cells
    cdef const long long[::1] cell_ptr
    cdef const double[:, ::1] edge_xy

    cdef Py_ssize_t bucket(self, double x, double y) noexcept nogil
    cdef int holds(self, Py_ssize_t cell, double x, double y) noexcept nogil


cdef class Planner(Cells):
    """Cells plus the per-cell candidate columns of one SetInit (see cdt_cli/getgoal.py)."""
    cdef const long long[::1] cand_ptr
    cdef const double[:, ::1] c  # (M, 11) candidate rows: Candidates.kernel_rows

    cdef void best_in_cell(
        self, Py_ssize_t cell, double x, double y,
        double* key, double* length, long long* row, double* qx, double* qy,
    ) noexcept nogil
    cdef void best(
        self, double x, double y, double* length, long long* row, double* qx, double* qy
    ) noexcept nogil
