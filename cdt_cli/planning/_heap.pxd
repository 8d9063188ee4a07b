# The binary heap of (key, id) entries shared by SetInit's roots (_setinit.pyx) and the
# point-to-point search's events (_point_to_point.pyx).


cdef inline bint before(double ka, long long ia, double kb, long long ib) noexcept nogil:
    """(ka, ia) < (kb, ib) as tuples."""
    if ka != kb:
        return ka < kb
    return ia < ib


cdef class Heap:
    """Python's heapq on (key, id) tuples, in growable arrays: entries pop in the same order."""
    cdef double[::1] key
    cdef long long[::1] ids
    cdef Py_ssize_t size

    cdef int push(self, double k, long long v) except -1 nogil
    cdef void rise(self, Py_ssize_t pos, double k, long long v) noexcept nogil
    cdef void pop(self, double* k, long long* v) noexcept nogil
    cdef int _grow(self) except -1
