# Shewchuk's orientation test for the compiled kernels, the same as cdt_cli/geometry/predicates.py:
# the float filter with its forward error bound, then the exact integer test (in Python, only
# for the rare point within rounding of a line). Inline, so every kernel that needs it shares
# this one definition.

from libc.math cimport fabs, floor

cdef extern from *:
    """
    /* Shewchuk's ccwerrboundA = (3 + 16 eps) eps, eps = 2^-53 */
    #define CDT_ERRBOUND ((3.0 + 16.0 * 1.1102230246251565e-16) * 1.1102230246251565e-16)
    #define CDT_LATTICE_PRODUCT 4503599627370496.0
    """
    const double ERRBOUND "CDT_ERRBOUND"
    const double LATTICE_PRODUCT "CDT_LATTICE_PRODUCT"

# orient_filter's answer when floats cannot tell
cdef enum:
    UNSURE = 2


cdef inline int orient_filter(
    double ax, double ay, double bx, double by, double px, double py
) noexcept nogil:
    """Sign of (a - p) x (b - p) when the float filter decides it, else UNSURE."""
    cdef double left = (ax - px) * (by - py)
    cdef double right = (ay - py) * (bx - px)
    cdef double det = left - right
    cdef double bound = ERRBOUND * (fabs(left) + fabs(right))
    if det > bound:
        return 1
    if det < -bound:
        return -1
    if (ax == px or by == py) and (ay == py or bx == px):
        return 0
    cdef double k = 1.0
    while k <= 8.0:
        # on a lattice of step 1 / k (pixel corners, centres, a field at a finer scale), the
        # scaled coordinates are integers, and when their products stay below 2^52 every
        # operation on them is exact: the sign is that of the scaled determinant
        if (
            floor(k * ax) == k * ax and floor(k * ay) == k * ay
            and floor(k * bx) == k * bx and floor(k * by) == k * by
            and floor(k * px) == k * px and floor(k * py) == k * py
        ):
            left = (k * ax - k * px) * (k * by - k * py)
            right = (k * ay - k * py) * (k * bx - k * px)
            if fabs(left) + fabs(right) < LATTICE_PRODUCT:
                det = left - right
                return (det > 0) - (det < 0)
            return UNSURE
        k *= 2.0
    return UNSURE


cdef inline int orient(
    double ax, double ay, double bx, double by, double px, double py
) noexcept nogil:
    """Exact sign of (a - p) x (b - p): +1 p left of a -> b, -1 right, 0 on the line."""
    cdef int s = orient_filter(ax, ay, bx, by, px, py)
    if s != UNSURE:
        return s
    with gil:
        from cdt_cli.geometry.predicates import orient_exact

        return orient_exact(ax, ay, bx, by, px, py)
