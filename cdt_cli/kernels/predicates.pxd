# Shewchuk's orientation test for the compiled kernels, the same as cdt_cli/predicates.py:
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
    if (
        fabs(left) + fabs(right) < LATTICE_PRODUCT
        and floor(ax) == ax and floor(ay) == ay and floor(bx) == bx and floor(by) == by
        and floor(px) == px and floor(py) == py
    ):
        return (det > 0) - (det < 0)
    return UNSURE


cdef inline int orient(
    double ax, double ay, double bx, double by, double px, double py
) noexcept nogil:
    """Exact sign of (a - p) x (b - p): +1 p left of a -> b, -1 right, 0 on the line."""
    cdef int s = orient_filter(ax, ay, bx, by, px, py)
    if s != UNSURE:
        return s
    with gil:
        from cdt_cli.predicates import orient_exact

        return orient_exact(ax, ay, bx, by, px, py)
