"""The compiled orientation test (``_predicates.pxd``) for Python callers: one point, or numpy
arrays in one pass without the GIL, so that Python code and the kernels decide every sign with
the same predicate."""

import numpy as np

from cdt_cli.geometry._predicates cimport orient


def orient_one(double ax, double ay, double bx, double by, double px, double py) -> int:
    """Exact sign of (a - p) x (b - p) for one point."""
    return orient(ax, ay, bx, by, px, py)


def orient_many(ax, ay, bx, by, px, py):
    """Exact signs of (a - p) x (b - p) over broadcast arrays (int8, the broadcast shape)."""
    cols = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (ax, ay, bx, by, px, py)))
    shape = cols[0].shape
    cdef const double[::1] a0 = np.ascontiguousarray(cols[0]).ravel()
    cdef const double[::1] a1 = np.ascontiguousarray(cols[1]).ravel()
    cdef const double[::1] b0 = np.ascontiguousarray(cols[2]).ravel()
    cdef const double[::1] b1 = np.ascontiguousarray(cols[3]).ravel()
    cdef const double[::1] p0 = np.ascontiguousarray(cols[4]).ravel()
    cdef const double[::1] p1 = np.ascontiguousarray(cols[5]).ravel()
    out = np.empty(a0.shape[0], dtype=np.int8)
    cdef signed char[::1] o = out
    cdef Py_ssize_t i
    with nogil:
        for i in range(a0.shape[0]):
            o[i] = <signed char>orient(a0[i], a1[i], b0[i], b1[i], p0[i], p1[i])
    return out.reshape(shape)
