"""The exact distance field's pass over pixel runs: GetGoal's own closed form at every centre.

``cdt_cli.planning.field`` finds, for every cell and pixel row, the run of columns whose centres may
lie in the cell (found within a hair). Here, the centres at either end of a run that are not
strictly inside the cell (on or past a wall, cutline or corner, decided exactly) are answered by
``GoalEvaluator.best``, which locates them and takes the minimum over every cell holding them, as
GetGoal does; the centres between them are strictly inside (a convex cell's interior meets a
row in an open interval), so no other cell holds them and ``GoalEvaluator.best_in_cell`` over this
cell alone is GetGoal's answer. Either way the value is GetGoal's, bit for bit.
"""

from cpython.exc cimport PyErr_CheckSignals
from cython cimport floating
from libc.math cimport INFINITY

from cdt_cli.planning._getgoal cimport GoalEvaluator, drawn
from cdt_cli.geometry._predicates cimport orient


cdef inline bint strictly_inside(
    GoalEvaluator p, Py_ssize_t cell, double x, double y
) noexcept nogil:
    """Whether (x, y) is strictly left of every edge of the cell (in its interior), exactly."""
    cdef Py_ssize_t e
    for e in range(p.cell_ptr[cell], p.cell_ptr[cell + 1]):
        if orient(
            p.edge_xy[e, 0], p.edge_xy[e, 1], p.edge_xy[e, 2], p.edge_xy[e, 3], x, y
        ) <= 0:
            return False
    return True


cdef inline double located(GoalEvaluator p, double x, double y) noexcept nogil:
    """GetGoal's length at a centre that may lie in several cells, or in none (inf)."""
    cdef double length, qx, qy
    cdef long long row
    p.best(x, y, &length, &row, &qx, &qy)
    return length


cdef inline double in_cell(GoalEvaluator p, Py_ssize_t cell, double x, double y) noexcept nogil:
    """GetGoal's length at a centre that only ``cell`` holds."""
    cdef double key = INFINITY, length = INFINITY, qx, qy
    cdef long long row = -1
    p.best_in_cell(cell, x, y, &key, &length, &row, &qx, &qy)
    return drawn(p, row, x, y, qx, qy, length) if row >= 0 else length


def fill_rows(
    GoalEvaluator planner,
    const double[::1] xs,
    const double[::1] ys,
    const long long[::1] row_ptr,
    const int[::1] run_cell,
    const long long[::1] run_lo,
    const long long[::1] run_hi,
    double unit,
    floating[:, ::1] out,
    Py_ssize_t first,
    Py_ssize_t last,
    const unsigned char[::1] stop,
):
    """Fill rows first..last - 1 of ``out``: inf, then ``unit`` x GetGoal's length on each of
    the row's runs ``row_ptr[r]..row_ptr[r + 1] - 1`` (cell, first and last column). The GIL
    is released, so bands of rows run in parallel threads (and touch their own memory first).

    Between rows the band stops when ``stop[0]`` is set (another thread was interrupted) and,
    in the main thread, services Ctrl-C (KeyboardInterrupt), so an interrupt waits one row."""
    cdef Py_ssize_t r, i, c, a, b, cell
    cdef double y
    with nogil:
        for r in range(first, last):
            if stop[0]:
                break
            with gil:
                PyErr_CheckSignals()
            out[r, :] = INFINITY
            y = ys[r]
            for i in range(row_ptr[r], row_ptr[r + 1]):
                cell, a, b = run_cell[i], run_lo[i], run_hi[i]
                while a <= b and not strictly_inside(planner, cell, xs[a], y):
                    out[r, a] = <floating>(located(planner, xs[a], y) * unit)
                    a += 1
                while b >= a and not strictly_inside(planner, cell, xs[b], y):
                    out[r, b] = <floating>(located(planner, xs[b], y) * unit)
                    b -= 1
                for c in range(a, b + 1):
                    out[r, c] = <floating>(in_cell(planner, cell, xs[c], y) * unit)
