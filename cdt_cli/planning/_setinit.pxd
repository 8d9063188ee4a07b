# SetInit's cone clip, declared here so that the point-to-point search (_point_to_point.pyx)
# narrows its windows with the very same formula.

cdef bint clip(
    const double* line, double rx, double ry, double e0x, double e0y, double e1x, double e1y,
    double sg, double* out,
) noexcept nogil
