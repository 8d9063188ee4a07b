# GetGoal's closed form, compiled: declared here so that other kernels (the distance field)
# evaluate the very same formula.

from cdt_cli.mesh._locate cimport Cells


cdef class Planner(Cells):
    """Cells plus the per-cell candidate columns of one SetInit (see cdt_cli/planning/getgoal.py)."""
    cdef const long long[::1] cand_ptr
    cdef const double[:, ::1] c  # (M, 11) candidate rows: Candidates.kernel_rows

    cdef void best_in_cell(
        self, Py_ssize_t cell, double x, double y,
        double* key, double* length, long long* row, double* qx, double* qy,
    ) noexcept nogil
    cdef void best(
        self, double x, double y, double* length, long long* row, double* qx, double* qy
    ) noexcept nogil
