"""Python's heapq on (key, id) tuples in growable arrays, for the compiled searches: SetInit's
root heap (``_setinit.pyx``) and the point-to-point search's events (``_point_to_point.pyx``);
``doubled`` grows their arrays."""

import numpy as np


cdef class Heap:
    def __init__(self, Py_ssize_t capacity=16):
        self.key = np.empty(max(16, capacity))
        self.ids = np.empty(max(16, capacity), dtype=np.int64)
        self.size = 0

    cdef int push(self, double k, long long v) except -1 nogil:
        """heapq.heappush: append, then sift the new entry up."""
        if self.size == self.key.shape[0]:
            with gil:
                self._grow()
        self.size += 1
        self.rise(self.size - 1, k, v)
        return 0

    cdef void rise(self, Py_ssize_t pos, double k, long long v) noexcept nogil:
        """heapq's _siftdown: place entry (k, v), free slot ``pos``, on its way to the top."""
        cdef Py_ssize_t parentpos
        while pos > 0:
            parentpos = (pos - 1) >> 1
            if before(k, v, self.key[parentpos], self.ids[parentpos]):
                self.key[pos] = self.key[parentpos]
                self.ids[pos] = self.ids[parentpos]
                pos = parentpos
                continue
            break
        self.key[pos] = k
        self.ids[pos] = v

    cdef void pop(self, double* k, long long* v) noexcept nogil:
        """heapq.heappop (the heap is not empty): the last entry replaces the top and sifts
        down to a leaf, then up."""
        cdef double lastk
        cdef long long lastv
        cdef Py_ssize_t pos = 0, childpos, rightpos, endpos
        self.size -= 1
        lastk = self.key[self.size]
        lastv = self.ids[self.size]
        if self.size == 0:
            k[0], v[0] = lastk, lastv
            return
        k[0], v[0] = self.key[0], self.ids[0]
        endpos = self.size
        childpos = 1
        while childpos < endpos:
            rightpos = childpos + 1
            if rightpos < endpos and not before(
                self.key[childpos], self.ids[childpos], self.key[rightpos], self.ids[rightpos]
            ):
                childpos = rightpos
            self.key[pos] = self.key[childpos]
            self.ids[pos] = self.ids[childpos]
            pos = childpos
            childpos = 2 * pos + 1
        self.rise(pos, lastk, lastv)

    cdef int _grow(self) except -1:
        self.key, self.ids = doubled(self.key), doubled(self.ids)
        return 0


def doubled(a):
    """A new array of twice the rows of (array or memoryview) ``a``, the first half a copy of
    it: how the compiled searches grow their arrays."""
    a = np.asarray(a)
    out = np.empty((2 * a.shape[0],) + a.shape[1:], dtype=a.dtype)
    out[: a.shape[0]] = a
    return out
