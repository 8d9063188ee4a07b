# SetInit's window step, declared here so that the point-to-point search (_point_to_point.pyx)
# narrows its windows with the very same formulas: the cone a root sees through the part of a
# cutline it won, the reflex corners in it, and its projection onto the next cutlines.

from libc.float cimport DBL_MAX, DBL_MIN
from libc.math cimport fabs, hypot, sqrt

from cdt_cli.geometry._predicates cimport orient
from cdt_cli.planning._envelope cimport nb_max, nb_min


cdef struct Cone:
    double ex0, ey0, ex1, ey1  # exact edges: the won interval's ends, relative to the root
    double px0, py0, px1, py1  # widened edges, for propagation
    double sg  # orientation of the cone
    double rx, ry, qx0, qy0, qx1, qy1  # the root and the window's ends (exact in-cone test)
    int side  # orient(root, q0, q1): 0 for a cone with no interior


cdef inline bint clip(
    const double* line, double rx, double ry, double e0x, double e0y, double e1x, double e1y,
    double sg, double* out,
) noexcept nogil:
    """Part [u0, u1] of cutline ``line`` inside the cone from (rx, ry) between rays e0, e1."""
    cdef double u0 = 0.0, u1 = 1.0
    cdef double qx = line[0] - rx, qy = line[1] - ry
    cdef double ex = qx + line[2], ey = qy + line[3]
    cdef double f[4]
    cdef double f0, f1
    cdef int j
    # f(u) = sg * cross(e0, X(u) - R) >= 0 and sg * cross(X(u) - R, e1) >= 0, linear in u
    f[0] = sg * (e0x * qy - e0y * qx)
    f[1] = sg * (e0x * ey - e0y * ex)
    f[2] = sg * (qx * e1y - qy * e1x)
    f[3] = sg * (ex * e1y - ey * e1x)
    for j in range(2):
        f0 = f[2 * j]
        f1 = f[2 * j + 1]
        if f0 < 0.0 and f1 < 0.0:
            return False
        if f0 < 0.0:
            u0 = nb_max(u0, f0 / (f0 - f1))
        elif f1 < 0.0:
            u1 = nb_min(u1, f0 / (f0 - f1))
    if u1 <= u0:
        return False
    out[0] = u0
    out[1] = u1
    return True


cdef inline bint cone_of(
    const double* line, double rx, double ry, double u0, double u1, double plo, double phi,
    double margin, double min_width, Cone* k,
) noexcept nogil:
    """The cone from root (rx, ry) through [u0, u1] of ``line``, widened by ``margin`` within
    [plo, phi]; False when it is too narrow to see anything its tip does not.

    Nearly parallel edges are not always a narrow cone: a root a hair beside the cutline's
    segment (a start next to it) sees through it almost half a turn. Its rounded cross
    product has no reliable sign, so that cone takes the exact side of the root."""
    cdef double w0 = nb_max(plo, u0 - margin)
    cdef double w1 = nb_min(phi, u1 + margin)
    cdef double width, scale, s0, s1
    k.ex0 = line[0] + u0 * line[2] - rx
    k.ey0 = line[1] + u0 * line[3] - ry
    k.ex1 = line[0] + u1 * line[2] - rx
    k.ey1 = line[1] + u1 * line[3] - ry
    k.px0 = line[0] + w0 * line[2] - rx
    k.py0 = line[1] + w0 * line[3] - ry
    k.px1 = line[0] + w1 * line[2] - rx
    k.py1 = line[1] + w1 * line[3] - ry
    # the window's ends as points (the cutline's own corners where the window reaches them),
    # so that which corners lie in the cone is decided exactly (``in_cone``)
    k.rx = rx
    k.ry = ry
    k.qx0 = line[0] if u0 == 0.0 else k.ex0 + rx
    k.qy0 = line[1] if u0 == 0.0 else k.ey0 + ry
    k.qx1 = line[5] if u1 == 1.0 else k.ex1 + rx
    k.qy1 = line[6] if u1 == 1.0 else k.ey1 + ry
    k.side = orient(rx, ry, k.qx0, k.qy0, k.qx1, k.qy1)
    width = k.px0 * k.py1 - k.py0 * k.px1
    # |sin| of the angle between the edges against min_width; hypot where the squares lose
    # precision (a root within 1e-154 of the cutline squares its edge into the subnormals, or
    # to zero, and every cone would look narrow; past 1e154 they overflow), the square roots
    # elsewhere (a tenth the cost)
    s0 = k.px0 * k.px0 + k.py0 * k.py0
    s1 = k.px1 * k.px1 + k.py1 * k.py1
    if DBL_MIN <= s0 <= DBL_MAX and DBL_MIN <= s1 <= DBL_MAX:  # normal: sqrt is as exact
        scale = sqrt(s0) * sqrt(s1)
    else:
        scale = hypot(k.px0, k.py0) * hypot(k.px1, k.py1)
    # Nearly parallel edges, or edges whose rounded cross product disagrees with the exact
    # side (an edge to a window's end a hair from the root is rounded by far more than
    # min_width of its length: a start 3.8e-16 off a cutline, 0.03 from its end, saw almost
    # half a turn through it the wrong way round, and nothing beyond): a narrow cone when
    # they point the same way (its width is rounding's), else almost half a turn, oriented by
    # the exact side.
    if fabs(width) <= min_width * scale or (k.side != 0 and (width > 0) != (k.side > 0)):
        if k.side == 0 or k.px0 * k.px1 + k.py0 * k.py1 > 0:
            return False
        k.sg = k.side
    else:
        k.sg = 1.0 if width > 0 else -1.0
    return True


cdef inline bint in_cone(const Cone* k, double x, double y) noexcept nogil:
    """Whether the point (x, y) lies in the closed cone from the root through the window's
    ends, decided exactly: a sliver's tip a hair outside the cone is not (it is reached around
    the sliver, as a root of its own)."""
    return (
        k.side != 0
        and k.side * orient(k.rx, k.ry, k.qx0, k.qy0, x, y) >= 0
        and k.side * orient(k.rx, k.ry, k.qx1, k.qy1, x, y) <= 0
    )


cdef inline bint project(
    const double* l2, double rx, double ry, const Cone* k, double* ab, double* pq
) noexcept nogil:
    """The window the cone makes on cutline ``l2``: its exact part ``ab`` and widened part
    ``pq``; False when the cone misses it."""
    if not clip(l2, rx, ry, k.ex0, k.ey0, k.ex1, k.ey1, k.sg, ab):
        return False
    if not clip(l2, rx, ry, k.px0, k.py0, k.px1, k.py1, k.sg, pq):
        pq[0] = ab[0]
        pq[1] = ab[1]
    return True


cdef inline bint in_fan(
    const long long* fan, Py_ssize_t f0, Py_ssize_t f1, long long cell
) noexcept nogil:
    """Whether ``cell`` is one of a root's own cells fan[f0:f1] (seen whole, no window)."""
    cdef Py_ssize_t j
    for j in range(f0, f1):
        if fan[j] == cell:
            return True
    return False
