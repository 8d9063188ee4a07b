"""GetGoal's closed form: the one implementation, for one goal or millions.

``GoalEvaluator`` is the locator's ``CellLocator`` (``mesh/_locate.pyx``) plus one SetInit's
candidates. ``GoalEvaluator.best_in_cell`` is the closed form of ``cdt_cli.planning.getgoal``
over one cell's candidates:
every goal, single or batched, and every pixel of the distance field, goes through it.
"""

from libc.math cimport INFINITY, NAN, fabs, isfinite, sqrt

from cpython.exc cimport PyErr_CheckSignals
from cpython.object cimport PyObject, PyTypeObject
from cpython.ref cimport Py_DECREF, Py_INCREF
from libc.string cimport memcpy

cimport numpy as cnp

from cdt_cli.errors import CdtError
from cdt_cli.geometry._predicates cimport orient
from cdt_cli.planning._chain cimport on_segment
from cdt_cli.mesh._locate cimport INSIDE, OUTSIDE, CellLocator

# Compiled loops over many goals check for Ctrl-C every this many (a few milliseconds of work).
cdef enum:
    SIGNAL_EVERY = 4096


cdef extern from "Python.h":
    # What a slot's member descriptor records (CPython's descrobject.h, structmember.h).
    ctypedef struct PyMemberDef:
        int type
        Py_ssize_t offset
        int flags

    ctypedef struct PyMemberDescrObject:
        PyMemberDef* d_member

    PyObject* PyType_GenericAlloc(PyTypeObject* tp, Py_ssize_t n)  # object's tp_alloc

cdef enum:
    OBJECT_EX = 16  # T_OBJECT_EX (Py_T_OBJECT_EX): a slot holding any object

cnp.import_array()

#: ``CLAMP`` (``_getgoal.pxd``) for Python, where tests check it against
#: ``geometry.tolerances.CLAMP_PENALTY``.
CLAMP_FACTOR = CLAMP
#: ``NEAR_PARALLEL`` (``_getgoal.pxd``) for Python, checked against the named tolerance too.
NEAR_PARALLEL_SIN2 = NEAR_PARALLEL
#: ``SHADOW_BAND`` (``_getgoal.pxd``) for Python, checked against the named tolerance too.
SHADOW_BAND_FRACTION = SHADOW_BAND
#: ``TURN_SIN`` (``_getgoal.pxd``) for Python, checked against the named tolerance too.
TURN_SIN_BOUND = TURN_SIN


cdef inline void rank_cell(
    GoalEvaluator self, Py_ssize_t cell, double x, double y,
    double* key, double* length, long long* row, double* qx, double* qy,
    const long long* unseen, Py_ssize_t n_unseen, bint check,
) noexcept nogil:
    """``GoalEvaluator.best_in_cell``'s ranking of one cell, without the rows ``unseen``, and
    with ``check`` only of candidates that ``answers`` (inline: the first ranking, with none
    and no check, compiles to the loop alone)."""
    cdef Py_ssize_t k, i
    cdef double ux, uy, px, py, pen, v, straight
    cdef const double* c
    for k in range(self.cand_ptr[cell], self.cand_ptr[cell + 1]):
        c = &self.c[k, 0]  # a pointer, not a memoryview: no reference counting per call
        ux = x - c[0]
        uy = y - c[1]
        straight = c[2] + sqrt(ux * ux + uy * uy)
        if straight >= key[0]:
            continue
        v = closed_form(c, x, y, &px, &py, &pen)
        if v * pen >= key[0]:
            continue
        for i in range(n_unseen):
            if unseen[i] == k:
                break
        else:
            if not check or answers(self, cell, c, &self.side[k, 0], x, y, px, py):
                key[0] = v * pen
                length[0] = v
                row[0] = k
                qx[0] = px
                qy[0] = py


cdef class GoalEvaluator(CellLocator):
    def __init__(
        self, cells_args: tuple, const long long[::1] cand_ptr, const double[:, ::1] rows,
        const double[:, ::1] side, const int[::1] cand_root, const double[:, ::1] root_xy,
        const int[::1] parent, const double[::1] g,
    ):
        """``rows``: ``Candidates.kernel_rows``, one row a candidate (its values share one or
        two cache lines, which is what goals scattered over a large map read at random);
        ``side``: ``root_sides``, for ``into_obstacle`` and ``drawn_length``; ``cand_root``
        each row's root; ``root_xy``, ``parent`` (``Init._roots``) and ``g`` the roots', whose
        chain an answer's length is summed along (``drawn_length``)."""
        CellLocator.__init__(self, *cells_args)
        self.cand_ptr = cand_ptr
        self.c = rows
        self.side = side
        self.cand_root = cand_root
        self.root_xy, self.parent, self.g = root_xy, parent, g

    cdef void best_in_cell(
        self, Py_ssize_t cell, double x, double y,
        double* key, double* length, long long* row, double* qx, double* qy,
    ) noexcept nogil:
        """Improve (key, length, row, q) with cell ``cell``'s candidates for goal (x, y).

        A candidate whose lower bound g + |r - x| cannot beat ``key`` is skipped; one entering
        at an end of J is ranked CLAMP behind (``key`` = length x penalty). The cell's winner
        answers only if it ``answers``: else it is turned down and the cell ranked again
        without it (the same winner as asking each candidate in turn: the first of the least
        key among those that answer)."""
        cdef double key0 = key[0], length0 = length[0], qx0 = qx[0], qy0 = qy[0]
        cdef long long row0 = row[0]
        cdef long long unseen[MAX_UNSEEN]
        cdef Py_ssize_t n_unseen = 0
        rank_cell(self, cell, x, y, key, length, row, qx, qy, unseen, 0, False)
        while row[0] != row0 and not answers(
            self, cell, &self.c[row[0], 0], &self.side[row[0], 0], x, y, qx[0], qy[0]
        ):
            unseen[n_unseen] = row[0]
            n_unseen += 1
            key[0], length[0], row[0], qx[0], qy[0] = key0, length0, row0, qx0, qy0
            if n_unseen == MAX_UNSEEN:
                rank_cell(self, cell, x, y, key, length, row, qx, qy, unseen, 0, True)
                return
            rank_cell(self, cell, x, y, key, length, row, qx, qy, unseen, n_unseen, False)

    cdef void best(
        self, double x, double y, double* length, long long* row, double* qx, double* qy
    ) noexcept nogil:
        """The best candidate over every cell holding (x, y): length inf, row -1 for none."""
        cdef double key = INFINITY
        cdef Py_ssize_t b, kb, cell
        cdef int where
        length[0], row[0], qx[0], qy[0] = INFINITY, -1, NAN, NAN
        if not (isfinite(x) and isfinite(y)):
            return
        b = self.bucket(x, y)
        if b < 0:
            return
        for kb in range(self.bucket_ptr[b], self.bucket_ptr[b + 1]):
            cell = self.bucket_cells[kb]
            where = self.holds(cell, x, y)
            if where != OUTSIDE:
                self.best_in_cell(cell, x, y, &key, length, row, qx, qy)
                if where == INSIDE:
                    break
        if row[0] >= 0:
            length[0] = drawn(self, row[0], x, y, qx[0], qy[0], length[0])

    def answer_one(self, double x, double y) -> tuple:
        """(length, row, via x, via y) for one local goal; row -1 when nothing reaches it."""
        cdef double length, qx, qy
        cdef long long row
        self.best(x, y, &length, &row, &qx, &qy)
        return length, row, qx, qy

    def answer(
        self, const double[:, ::1] goals, double[::1] length, long long[::1] row,
        double[:, ::1] via,
    ):
        """``answer_one`` for every row of ``goals``, into the output arrays."""
        cdef Py_ssize_t i
        for i in range(goals.shape[0]):
            if i % SIGNAL_EVERY == 0:
                PyErr_CheckSignals()
            self.best(goals[i, 0], goals[i, 1], &length[i], &row[i], &via[i, 0], &via[i, 1])


cdef class UserResults:
    """A compiled answer's two ends in the map's frame: a point given as two numbers
    converted to the local frame (a translation and scale, as ``Frame.point_to_pixel``), and
    the ``GoalResult`` of a path found to it, made as the checked Python path makes it, bit for
    bit (the path converted as ``Map.to_user`` converts it, ending at the goal as given). For
    ``GoalTracer`` (``Init.get_goal``) and the point-to-point search (``Map.path``) alike."""

    def __init__(self, frame, double unit, result):
        """``frame``: the map's ``Frame``, None for a map planned in a projection (then no
        point is converted here: ``local`` refuses all); ``unit``: ``Map.unit``; ``result``:
        the ``GoalResult`` class."""
        import numpy as np

        self.planar = frame is not None
        origin, scale = (frame.origin, frame.scale) if self.planar else ((0.0, 0.0), (1.0, 1.0))
        self.ox, self.oy = origin
        self.sx, self.sy = scale
        self.identity = origin == (0.0, 0.0) and scale == (1.0, 1.0)  # as Frame.to_frame
        self.unit, self.result_type = unit, result
        for i, off in enumerate(slot_offsets(result)):
            self.offset[i] = off
        self.float64 = np.float64

    cdef bint local(self, p, double* x, double* y, double* lx, double* ly) except -1:
        """Whether ``p`` is a tuple or list of two numbers (``number``), finite, in a planar
        frame: then (x, y) as given and (lx, ly) in the local frame."""
        if not self.planar or not (type(p) is tuple or type(p) is list) or len(p) != 2:
            return False
        if not (self.number(p[0], x) and self.number(p[1], y) and isfinite(x[0])
                and isfinite(y[0])):
            return False
        lx[0] = (x[0] - self.ox) / self.sx
        ly[0] = (y[0] - self.oy) / self.sy
        return True

    cdef object found(self, goal, double x, double y, cnp.ndarray local, double length):
        """``GoalResult(goal, True, length * unit, path, None, None, local)`` for the local
        waypoints ``local`` of a path to ``goal`` as given ((x, y) as ``local`` read it)."""
        cdef Py_ssize_t k = cnp.PyArray_DIM(local, 0), i
        cdef const double* w = <const double*>cnp.PyArray_DATA(local)
        cdef double* o
        cdef cnp.ndarray path
        if self.identity:  # to_user shares the local path, which ends at the goal
            path = local
        else:
            path = waypoints(k)
            o = <double*>cnp.PyArray_DATA(path)
            for i in range(k - 1):
                o[2 * i] = self.ox + self.sx * w[2 * i]
                o[2 * i + 1] = self.oy + self.sy * w[2 * i + 1]
            o[2 * k - 2], o[2 * k - 1] = x, y
        return self.result(goal, x, y, True, length * self.unit, path, local)

    cdef object unreachable(self, goal, double x, double y):
        """``GoalResult(goal, False, inf, None)``: a goal in the free space that no path
        reaches."""
        return self.result(goal, x, y, False, INFINITY, None, None)

    cdef object result(self, goal, double x, double y, reached, distance, path, local):
        """``GoalResult(goal, reached, distance, path, None, None, local)``, the goal as the
        checked path records it (``api._point``: a tuple of two floats, the very object when
        it is one), made as the dataclass ``__init__`` makes it (every slot set from its
        argument, see ``slot_offsets``) without that Python frame: a third of a get_goal."""
        if type(goal) is not tuple or type(goal[0]) is not float or type(goal[1]) is not float:
            goal = (x, y)
        cdef PyObject* values[N_FIELDS]
        values[0], values[1], values[2] = <PyObject*>goal, <PyObject*>reached, <PyObject*>distance
        values[3], values[4], values[5] = <PyObject*>path, <PyObject*>None, <PyObject*>None
        values[6] = <PyObject*>local
        cdef PyObject* o = PyType_GenericAlloc(<PyTypeObject*>self.result_type, 0)
        if o == NULL:
            raise MemoryError()
        r = <object>o
        Py_DECREF(r)  # the cast took a reference of its own
        cdef Py_ssize_t i
        for i in range(N_FIELDS):
            Py_INCREF(<object>values[i])
            (<PyObject**>(<char*>o + self.offset[i]))[0] = values[i]
        return r

    cdef bint number(self, v, double* out) except -1:
        """Whether ``v`` is a float, a numpy float64 or an int that ``float()`` converts
        exactly as it does here (into ``out``); anything else is left to the checks."""
        if type(v) is float or type(v) is self.float64:
            out[0] = v
            return True
        if type(v) is int:
            try:
                out[0] = v
            except OverflowError:
                return False
            return True
        return False


cdef class GoalTracer:
    """``Init.get_goal``'s common case in one compiled call: a goal given as two numbers in
    the map's frame, finite, in the free space and reached. It converts the point to the local
    frame, finds its best candidate (``GoalEvaluator.best``), traces the path (``trace_into``)
    and builds the ``GoalResult`` that ``Init.get_goal`` would, bit for bit (``UserResults``);
    every other goal is answered None and left to ``Init.get_goal``'s checks (every goal, on a
    map planned in a projection). ``trace_many`` traces the paths of a whole array of answered
    goals, for ``Init.get_goals`` and ``Init.paths``."""

    cdef GoalEvaluator ev
    cdef const int[::1] cand_root
    cdef const double[:, ::1] root_xy
    cdef const int[::1] parent
    cdef double[:, ::1] work  # one path's waypoints before they are copied out
    cdef object corners
    cdef UserResults out

    def __init__(
        self, GoalEvaluator ev, const int[::1] cand_root, const double[:, ::1] root_xy,
        const int[::1] parent, corners, frame, double unit, result,
    ):
        """``ev``, ``cand_root``: ``Init.planner`` and the candidates' roots; ``root_xy``,
        ``parent``, ``corners``: ``Init._chain()``; ``frame``, ``unit``, ``result``: see
        ``UserResults``."""
        import numpy as np

        self.ev, self.cand_root = ev, cand_root
        self.root_xy, self.parent, self.corners = root_xy, parent, corners
        self.out = UserResults(frame, unit, result)
        self.work = np.empty((parent.shape[0] + 2, 2))

    cpdef answer(self, goal):
        """The ``GoalResult`` of ``goal`` (a tuple or list of two floats or ints) when it is
        in the free space and reached, else None."""
        cdef double x, y, lx, ly, length, qx, qy
        cdef long long row
        if not self.out.local(goal, &x, &y, &lx, &ly):
            return None
        self.ev.best(lx, ly, &length, &row, &qx, &qy)
        if row < 0:
            return None
        local = traced(
            &self.root_xy[0, 0], &self.parent[0], self.parent.shape[0], self.cand_root[row],
            &self.ev.c[row, 0], lx, ly, qx, qy, self.corners, &self.work[0, 0],
        )
        return self.out.found(goal, x, y, local, length)

    def trace_many(
        self, const double[:, ::1] goals, const long long[::1] row, const double[:, ::1] via
    ):
        """(ptr, xy): the local-frame paths of many answered goals (``GoalEvaluator.answer``'s
        ``row`` and ``via``; none where ``row`` is -1), goal i's waypoints
        ``xy[ptr[i]:ptr[i + 1]]``, traced as ``answer`` traces one."""
        import numpy as np

        cdef Py_ssize_t n = goals.shape[0], i, total = 0, k
        ptr = np.zeros(n + 1, dtype=np.int64)
        cdef long long[::1] p = ptr
        for i in range(n):
            if row[i] >= 0:
                total += 2 + chain_length(
                    &self.parent[0], self.parent.shape[0], self.cand_root[row[i]]
                )
        xy = np.empty((total, 2))
        cdef double[:, ::1] o = xy
        for i in range(n):
            if i % SIGNAL_EVERY == 0:
                PyErr_CheckSignals()
            k = 0
            if row[i] >= 0:
                k = trace_into(
                    &self.root_xy[0, 0], &self.parent[0], self.parent.shape[0],
                    self.cand_root[row[i]], &self.ev.c[row[i], 0], goals[i, 0], goals[i, 1],
                    via[i, 0], via[i, 1], self.corners, &o[p[i], 0],
                )
            p[i + 1] = p[i] + k
        return ptr, xy[: p[n]]


cdef inline cnp.ndarray waypoints(Py_ssize_t k):
    """An uninitialised (k, 2) float64 array, by numpy's C API (``np.empty`` parses its
    arguments, a tenth of a get_goal)."""
    cdef cnp.npy_intp dims[2]
    dims[0], dims[1] = k, 2
    return cnp.PyArray_EMPTY(2, dims, cnp.NPY_FLOAT64, 0)


def slot_offsets(result) -> list:
    """Where each field of the ``result`` dataclass (``GoalResult``: slots, seven fields, all
    set by ``__init__`` from its arguments in order and nothing else) lies in an instance, from
    the fields' member descriptors; anything else is refused."""
    from dataclasses import fields

    names = [f.name for f in fields(result) if f.init]
    if len(names) != N_FIELDS or len(fields(result)) != N_FIELDS or hasattr(
        result, "__post_init__"
    ):
        raise TypeError(f"{result.__name__}.__init__ does more than set {N_FIELDS} fields")
    out = []
    cdef PyMemberDef* m
    for name in names:
        d = result.__dict__.get(name)
        if type(d).__name__ != "member_descriptor" or d.__objclass__ is not result:
            raise TypeError(f"{result.__name__}.{name} is not a slot")
        m = (<PyMemberDescrObject*><PyObject*>d).d_member
        if m.type != OBJECT_EX or m.flags != 0:
            raise TypeError(f"{result.__name__}.{name} is not a writable object slot")
        out.append(m.offset)
    return out


def get_goal(self, goal, *, snap=False):
    """GetGoal: the globally optimal path to one goal (a ``GoalResult``).

    A goal of two numbers, in the free space and reached, is answered in one compiled call
    (``GoalTracer.answer``); any other is checked by ``Init._get_goal_checked``, to the same
    result bit for bit. ``Init.get_goal`` is this function, compiled so that a call costs no
    Python frame (a tenth of the whole)."""
    cdef GoalTracer tracer = self._tracer
    if tracer is None:
        tracer = self.tracer
    r = tracer.answer(goal)
    return r if r is not None else self._get_goal_checked(goal, snap=snap)


def kernel_rows(const double[:, ::1] table):
    """(M, 11) rows for the closed form from (M, 7) candidate rows (rx, ry, g, ax, ay, bx, by),
    by ``fill_row``: the one formula the point-to-point search uses too."""
    import numpy as np

    out = np.empty((table.shape[0], 11))
    cdef double[:, ::1] o = out
    cdef Py_ssize_t k
    for k in range(table.shape[0]):
        fill_row(
            &o[k, 0], table[k, 0], table[k, 1], table[k, 2], table[k, 3], table[k, 4],
            table[k, 5], table[k, 6],
        )
    return out


def trace(
    const double[:, ::1] root_xy, const int[::1] parent, Py_ssize_t root,
    const double[::1] row, double gx, double gy, double vx, double vy, corners,
):
    """The (k, 2) waypoints start -> ... -> ``root`` -> (via) -> goal of one answered goal
    (see getgoal.trace_path): ``row`` the candidate's row (its interval J in columns 3-6),
    ``corners`` the set of corner coordinates."""
    import numpy as np

    work = np.empty((chain_length(&parent[0], parent.shape[0], root) + 2, 2))
    cdef double[:, ::1] w = work
    return traced(
        &root_xy[0, 0], &parent[0], parent.shape[0], root, &row[0], gx, gy, vx, vy, corners,
        &w[0, 0],
    )


cdef object traced(
    const double* xy, const int* parent, Py_ssize_t n_roots, Py_ssize_t root, const double* c,
    double gx, double gy, double vx, double vy, corners, double* work,
):
    """``trace_into`` through ``work`` (room for the root chain and two points), returned as a
    new (k, 2) array: how every caller gets one answered goal's waypoints."""
    cdef Py_ssize_t k = trace_into(xy, parent, n_roots, root, c, gx, gy, vx, vy, corners, work)
    cdef cnp.ndarray out = waypoints(k)
    memcpy(cnp.PyArray_DATA(out), work, k * 2 * sizeof(double))
    return out


cdef Py_ssize_t chain_length(const int* parent, Py_ssize_t n_roots, Py_ssize_t root) except -1:
    """How many roots the walk from ``root`` up the shortest-path tree visits (a cycle in the
    parent links, from a corrupt file, is an error, not an endless loop)."""
    cdef Py_ssize_t n = 0, r = root
    while r >= 0:
        n += 1
        if n > n_roots:
            raise CdtError("the shortest-path tree's parent links form a cycle")
        r = parent[r]
    return n


cdef Py_ssize_t trace_into(
    const double* xy, const int* parent, Py_ssize_t n_roots, Py_ssize_t root, const double* c,
    double gx, double gy, double vx, double vy, corners, double* out,
) except -1:
    """Write one answered goal's waypoints into ``out`` (room for the root chain and two
    points, x y interleaved) and return how many.

    The root chain start -> ... -> ``root`` (``xy`` and ``parent`` of the roots), then ``via``
    where it is a turn (``is_turn``), then the goal unless the path already ends there; a
    waypoint exactly on the segment between its neighbours (the exact orientation test says
    collinear, and it lies between them) is then dropped: which of several corners along one
    wall line a root chain passes through is a tie that rounding decides, and the path is the
    same without them, so SetInit and the point-to-point search give the same waypoints.
    """
    cdef Py_ssize_t n = chain_length(parent, n_roots, root), m, i, k, r = root
    for i in range(n - 1, -1, -1):
        out[2 * i], out[2 * i + 1] = xy[2 * r], xy[2 * r + 1]
        r = parent[r]
    m = n
    cdef double lx = xy[2 * root], ly = xy[2 * root + 1]
    cdef bint turn = is_turn(c, lx, ly, gx, gy, vx, vy, corners)
    if turn:
        out[2 * m], out[2 * m + 1] = vx, vy
        m += 1
        lx, ly = vx, vy
    if gx != lx or gy != ly or (parent[root] < 0 and not turn):
        out[2 * m], out[2 * m + 1] = gx, gy
        m += 1
    k = 1
    for i in range(1, m - 1):
        if not on_segment(
            out[2 * k - 2], out[2 * k - 1], out[2 * i], out[2 * i + 1], out[2 * i + 2],
            out[2 * i + 3],
        ):
            out[2 * k], out[2 * k + 1] = out[2 * i], out[2 * i + 1]
            k += 1
    if m > 1:
        out[2 * k], out[2 * k + 1] = out[2 * m - 2], out[2 * m - 1]
        k += 1
    return k


cdef bint is_turn(
    const double* c, double lx, double ly, double gx, double gy, double vx, double vy, corners
) except -1:
    """Whether the path last -> via -> goal must keep ``via``.

    ``via`` can be a turn only when the closed form clamped it to an end of the candidate's
    interval J (columns 3-6 of row ``c``; else it lies on the segment root -> goal). At an end
    of J that is a cutline end (a corner of the free space, in the set ``corners``) it is kept
    unless it lies exactly on that segment, however small the turn: dropping it would cut the
    corner. At an end of J inside the cutline (a crossover of two envelope pieces, in the open
    free space) it is kept unless the turn there is below rounding (``TURN_SIN``), where the
    exact path is the straight one through the crossover and the computed crossover is a
    rounding error beside it.
    """
    if not ((vx == c[3] and vy == c[4]) or (vx == c[5] and vy == c[6])):
        return False
    if (vx == lx and vy == ly) or (vx == gx and vy == gy):
        return False
    if (vx, vy) in corners:
        return orient(lx, ly, gx, gy, vx, vy) != 0 or not (
            min(lx, gx) <= vx <= max(lx, gx) and min(ly, gy) <= vy <= max(ly, gy)
        )
    return not slight_turn(lx, ly, gx, gy, vx, vy)

