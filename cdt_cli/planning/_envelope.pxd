# The exact encoding sets' lower envelopes (see envelope.pyx), declared here so that SetInit's
# propagation (setinit.pyx) calls them directly.

from libc.math cimport sqrt

# Python's (and numba's) max / min of two floats: the first argument unless the second is
# strictly greater / smaller (so ties, signed zeros and NaNs resolve exactly as they always did).
cdef inline double nb_max(double a, double b) noexcept nogil:
    return b if b > a else a


cdef inline double nb_min(double a, double b) noexcept nogil:
    return b if b < a else a


cdef inline double dist(const double* line, double t, double x, double y) noexcept nogil:
    # sqrt of the squared sum, as relax computes g (hypot's care for overflow costs 4x and
    # coordinates in the local frame are far from it)
    cdef double dx = line[0] + t * line[2] - x, dy = line[1] + t * line[3] - y
    return sqrt(dx * dx + dy * dy)


cdef inline double nearest(
    const double* line, double s0, double s1, double x, double y
) noexcept nogil:
    """Distance from (x, y) to the part [s0, s1] of the line (a row of cutline ``lines``:
    ax, ay, dx, dy, d.d)."""
    cdef double t = ((x - line[0]) * line[2] + (y - line[1]) * line[3]) / line[4]
    return dist(line, nb_min(nb_max(t, s0), s1), x, y)


cdef int crossings(
    const double* line, double rx, double ry, double gr, double qx, double qy, double gq,
    double lo, double hi, double* out,
) noexcept nogil


cdef enum:
    # the columns of ``Pool.slot``
    START = 0
    COUNT = 1
    CAP = 2


cdef class Pool:
    """Every cutline's envelope in one growable pool whose dead rows are reclaimed, and the
    won intervals of the last ``improve``."""
    cdef double[:, ::1] pt
    cdef long long[::1] proot
    cdef long long[:, ::1] slot  # per cutline: start, count, cap (and a pad)
    cdef long long* sl  # slot's rows, as a pointer (a memoryview's stride is not constant)
    cdef Py_ssize_t used, dead
    cdef public Py_ssize_t live  # pieces in every envelope
    cdef double[:, ::1] won

    cdef Py_ssize_t improve(
        self, Py_ssize_t c, const double* line, double lo, double hi, Py_ssize_t r,
        const double* xy, const double* g,
    ) except -1 nogil
    cdef Py_ssize_t _trim(
        self, Py_ssize_t c, const double* line, double rx, double ry, double gr,
        const double* xy, const double* g, Py_ssize_t nwon,
    ) noexcept nogil
    cdef Py_ssize_t ending_after(self, Py_ssize_t s, Py_ssize_t e, double x) noexcept nogil
    cdef bint _tied(
        self, Py_ssize_t k, const double* line, double t, double rx, double ry, double gr,
        const double* xy, const double* g,
    ) noexcept nogil
    cdef int _grow(self, Py_ssize_t cap) except -1
    cdef int _compact(self) except -1
    cdef int replace(self, Py_ssize_t c, long long r, Py_ssize_t nwon) except -1 nogil
    cdef int _reclaim(self) except -1 nogil
