"""GetGoal's candidate table, gathered from SetInit's envelopes in two passes over them.

The first pass counts each cell's candidates, the second writes them in place, so the memory
is the table itself (M rows of 7 doubles and M root ids) plus one sign byte a piece: no
per-candidate temporaries, no sort. Rows come in the order ``cdt_cli.planning.getgoal``
documents (per cell: pieces offered through the cutline's first cell, then its second, then
the cell's reflex corners, then the starts), which decides ties in the closed form.
"""

import numpy as np

from libc.math cimport INFINITY, fabs, hypot, isfinite, nextafter

from cdt_cli.geometry._predicates cimport orient


cdef inline double spacing(double x) noexcept nogil:
    """numpy.spacing of a non-negative x: the gap to the next larger double."""
    return nextafter(x, INFINITY) - x


cdef inline void on_cutline(
    double ax, double ay, double bx, double by, double ulps, double reach, double t,
    double* out,
) noexcept nogil:
    """a + t (b - a) on a cutline, exactly a (or b) where the computed point could only differ
    from that end by rounding (``ulps``: 4 ulps of the ends' largest coordinate; ``reach``: the
    cutline's length): a piece end a few ulps from a corner is that corner, so a path turning
    there turns at the corner itself, not a rounding error beside it."""
    out[0] = ax + t * (bx - ax)
    out[1] = ay + t * (by - ay)
    if t * reach <= ulps:
        out[0] = ax
        out[1] = ay
    if (1.0 - t) * reach <= ulps:
        out[0] = bx
        out[1] = by


cdef inline Py_ssize_t put(
    double[:, ::1] table, int[::1] root, Py_ssize_t row, double rx, double ry, double g,
    double ax, double ay, double bx, double by, long long r,
) noexcept nogil:
    table[row, 0] = rx
    table[row, 1] = ry
    table[row, 2] = g
    table[row, 3] = ax
    table[row, 4] = ay
    table[row, 5] = bx
    table[row, 6] = by
    root[row] = <int>r
    return row + 1


def gather(
    const double[:, ::1] corners,
    const int[:, ::1] cutlines,
    const int[:, ::1] cutline_cells,
    const signed char[:, ::1] cell_side,
    const long long[::1] cell_ptr,
    const int[::1] cell_corners,
    const unsigned char[::1] corner_reflex,
    const long long[::1] piece_ptr,
    const double[:, ::1] piece_t,
    const int[::1] piece_root,
    const double[:, ::1] root_xy,
    const double[::1] g,
    const long long[::1] start_ptr,
    const long long[::1] start_cells,
):
    """(ptr, table, root) of ``getgoal.Candidates`` (see ``getgoal.build_candidates``)."""
    cdef Py_ssize_t n_cells = cell_ptr.shape[0] - 1, n_cut = cutlines.shape[0]
    cdef Py_ssize_t n = corners.shape[0], n_pieces = piece_root.shape[0]
    cdef Py_ssize_t c, p, k, j, cell, phase, row = 0, total
    cdef long long r
    cdef double ax, ay, bx, by, dx, dy, ulps, reach, rx, ry
    cdef double pa[2]
    cdef double pb[2]
    cdef int side_c
    ptr_a = np.zeros(n_cells + 1, dtype=np.int64)
    side_a = np.empty(n_pieces, dtype=np.int8)
    cdef long long[::1] ptr = ptr_a
    cdef signed char[::1] side = side_a
    cdef long long[::1] cursor
    cdef double[:, ::1] table
    cdef int[::1] root
    table_a = np.empty((0, 7))
    root_a = np.empty(0, dtype=np.int32)
    for phase in range(2):
        if phase == 1:
            total = 0
            for cell in range(n_cells):
                total += ptr[cell + 1]
                ptr[cell + 1] = total
            cursor = ptr_a[:n_cells].copy()
            table_a = np.empty((total, 7))
            root_a = np.empty(total, dtype=np.int32)
        table = table_a
        root = root_a
        with nogil:
            # 1. envelope pieces, each offered to the cutline's cell(s) on the far side of its
            # root (exactly: a root a hair off the cutline's line is still on one side)
            for k in range(2):
                for c in range(n_cut):
                    ax = corners[cutlines[c, 0], 0]
                    ay = corners[cutlines[c, 0], 1]
                    bx = corners[cutlines[c, 1], 0]
                    by = corners[cutlines[c, 1], 1]
                    dx = bx - ax
                    dy = by - ay
                    cell = cutline_cells[c, k]
                    side_c = cell_side[c, k]  # exact, from the topology (getgoal._cell_sides)
                    ulps = 4.0 * spacing(max(fabs(ax), fabs(bx), fabs(ay), fabs(by)))
                    reach = hypot(dx, dy)
                    for p in range(piece_ptr[c], piece_ptr[c + 1]):
                        r = piece_root[p]
                        rx = root_xy[r, 0]
                        ry = root_xy[r, 1]
                        if phase == 0 and k == 0:
                            side[p] = orient(ax, ay, bx, by, rx, ry)
                        if side[p] * side_c >= 0:
                            continue
                        if phase == 0:
                            ptr[cell + 1] += 1
                            continue
                        on_cutline(ax, ay, bx, by, ulps, reach, piece_t[p, 0], pa)
                        on_cutline(ax, ay, bx, by, ulps, reach, piece_t[p, 1], pb)
                        cursor[cell] = put(
                            table, root, cursor[cell], rx, ry, g[r], pa[0], pa[1], pb[0], pb[1], r
                        )
            # 2. reflex corners of each cell, and each start in its own cells
            for cell in range(n_cells):
                for j in range(cell_ptr[cell], cell_ptr[cell + 1]):
                    r = cell_corners[j]
                    if not corner_reflex[r] or not isfinite(g[r]):
                        continue
                    if phase == 0:
                        ptr[cell + 1] += 1
                        continue
                    rx = root_xy[r, 0]
                    ry = root_xy[r, 1]
                    cursor[cell] = put(table, root, cursor[cell], rx, ry, g[r], rx, ry, rx, ry, r)
            for k in range(start_ptr.shape[0] - 1):
                rx = root_xy[n + k, 0]
                ry = root_xy[n + k, 1]
                for j in range(start_ptr[k], start_ptr[k + 1]):
                    cell = start_cells[j]
                    if phase == 0:
                        ptr[cell + 1] += 1
                        continue
                    cursor[cell] = put(table, root, cursor[cell], rx, ry, 0.0, rx, ry, rx, ry, n + k)
    return ptr_a, table_a, root_a
