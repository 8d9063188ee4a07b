# Shewchuk's orientation test for the compiled kernels, the same as cdt_cli/geometry/predicates.py
# (which calls these through geometry/_orient.pyx): the float filter with its forward error
# bound, then, for the rare point within rounding of a line, the exact sign in C by expansion
# arithmetic (Shewchuk's two-product and two-sum), without the GIL. Inline, so every kernel that
# needs it shares this one definition.

from libc.math cimport fabs

cdef extern from *:
    """
    #include <math.h>
    /* Shewchuk's ccwerrboundA = (3 + 16 eps) eps, eps = 2^-53 */
    #define CDT_ERRBOUND ((3.0 + 16.0 * 1.1102230246251565e-16) * 1.1102230246251565e-16)
    #define CDT_LATTICE_PRODUCT 4503599627370496.0

    /* x + y == a + b exactly (Knuth's two-sum; exact whatever the magnitudes, barring
       overflow) */
    static inline void cdt_two_sum(double a, double b, double *x, double *y) {
        double s = a + b, bv = s - a, av = s - bv;
        *x = s;
        *y = (a - av) + (b - bv);
    }

    /* x + y == a * b exactly (Dekker's product with Veltkamp's split; exact when neither the
       product nor its error term under- or overflows, which cdt_orient_exact arranges) */
    static inline void cdt_two_product(double a, double b, double *x, double *y) {
        double p = a * b;
        double c = 134217729.0 * a, ah = c - (c - a), al = a - ah;
        double d = 134217729.0 * b, bh = d - (d - b), bl = b - bh;
        *x = p;
        *y = al * bl - (((p - ah * bh) - al * bh) - ah * bl);
    }

    /* Exact sign of (a - p) x (b - p) = ax by - ax py - px by - ay bx + ay px + py bx: the six
       products as twelve floats summed into a nonoverlapping expansion (Shewchuk's
       grow-expansion with zero elimination), whose sign is that of its largest component.
       The six inputs are first scaled by one power of two (exact, the sign unchanged) so that
       the largest is about 2^500: then no product overflows, and none of the error terms
       underflows unless a nonzero input is below 2^-485 after scaling (some 290 orders of
       magnitude under the largest); for those it answers 2 (not decided). */
    static __attribute__((noinline)) int cdt_orient_exact(double ax, double ay, double bx, double by, double px,
                                double py) {
        double v[6] = {ax, ay, bx, by, px, py};
        double big = 0.0;
        int i, j, e, m = 0;
        for (i = 0; i < 6; i++) if (fabs(v[i]) > big) big = fabs(v[i]);
        if (big == 0.0) return 0;
        frexp(big, &e);
        for (i = 0; i < 6; i++) {
            double s = ldexp(v[i], 500 - e);
            if (s != 0.0 && fabs(s) < 0x1p-485) return 2;
            if (ldexp(s, e - 500) != v[i]) return 2;
            v[i] = s;
        }
        /* (i, j, sign) of each product */
        static const int terms[6][3] = {{0, 3, 1}, {0, 5, -1}, {4, 3, -1},
                                        {1, 2, -1}, {1, 4, 1}, {5, 2, 1}};
        double h[12], hi, lo, q, t;
        for (i = 0; i < 6; i++) {
            cdt_two_product(v[terms[i][0]], v[terms[i][1]], &hi, &lo);
            if (terms[i][2] < 0) { hi = -hi; lo = -lo; }
            double parts[2] = {lo, hi};
            for (int k = 0; k < 2; k++) {
                q = parts[k];
                int n = 0;
                for (j = 0; j < m; j++) {
                    cdt_two_sum(q, h[j], &q, &t);
                    if (t != 0.0) h[n++] = t;
                }
                if (q != 0.0) h[n++] = q;
                m = n;
            }
        }
        if (m == 0) return 0;
        return (h[m - 1] > 0) - (h[m - 1] < 0);
    }
    /* orient where the float filter cannot tell and no factor is zero: on a lattice of step
       1 / k (pixel corners, centres, a field at a finer scale; k = 1, 2, 4, 8) the scaled
       coordinates are integers, and when their products stay below 2^52 every operation on
       them is exact, so the sign is that of the scaled determinant; else the expansion. 2 when
       neither can tell. Out of line, so that the inline test stays small. */
    static __attribute__((noinline)) int cdt_orient_slow(double ax, double ay, double bx, double by,
                                                          double px, double py) {
        for (double k = 1.0; k <= 8.0; k *= 2.0) {
            if (floor(k * ax) == k * ax && floor(k * ay) == k * ay && floor(k * bx) == k * bx
                && floor(k * by) == k * by && floor(k * px) == k * px && floor(k * py) == k * py) {
                double left = (k * ax - k * px) * (k * by - k * py);
                double right = (k * ay - k * py) * (k * bx - k * px);
                if (fabs(left) + fabs(right) < CDT_LATTICE_PRODUCT) {
                    double det = left - right;
                    return (det > 0) - (det < 0);
                }
                break;
            }
        }
        return cdt_orient_exact(ax, ay, bx, by, px, py);
    }
    """
    const double ERRBOUND "CDT_ERRBOUND"
    int orient_slow "cdt_orient_slow"(
        double ax, double ay, double bx, double by, double px, double py
    ) noexcept nogil

# cdt_orient_slow's answer when neither the lattice nor the expansion can tell
cdef enum:
    UNSURE = 2


cdef inline int orient(
    double ax, double ay, double bx, double by, double px, double py
) noexcept nogil:
    """Exact sign of (a - p) x (b - p): +1 p left of a -> b, -1 right, 0 on the line.

    Only the float filter and the zero factors (points collinear along an axis, common on grid
    maps) are here, small enough for the compiler to inline into every caller; the rest is
    out of line."""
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
    cdef int s = orient_slow(ax, ay, bx, by, px, py)
    if s != UNSURE:
        return s
    return orient_python(ax, ay, bx, by, px, py)


cdef inline int orient_python(
    double ax, double ay, double bx, double by, double px, double py
) noexcept with gil:
    """Inputs some 290 orders of magnitude apart: the sign in Python's integers. A function of
    its own, so that the callers above hold no Python object and never take the GIL on their
    way out (Cython cleans a function's object locals up with the GIL held)."""
    from cdt_cli.geometry.predicates import orient_exact

    return orient_exact(ax, ay, bx, by, px, py)
