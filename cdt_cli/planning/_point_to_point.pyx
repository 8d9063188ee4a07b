"""The point-to-point search, compiled: SetInit made goal-directed and lazy, stopped early.

SetInit (``_setinit.pyx``) settles roots in order of g and, on settling one, pushes its
visibility windows through the whole map at once. Here roots *and* windows are events of one
priority queue, keyed by a lower bound on any path to the goal through them (an A*):

- a root r: g(r) + h(r), h(r) at least |r - x| (x the goal), when the route from start
  to goal is a chain of blocks the bridges still to cross (``set_exits``), and with landmarks
  (``set_landmarks``) |d(L, x) - d(L, r)| for each landmark L (``lm_bound``);
- a window of root r on an interval J of a cutline: g(r) + min over p in J of |r - p| + |p - x|,
  GetGoal's closed form (``_getgoal.pxd``), so a window toward the goal comes first and one
  leading away waits, usually for ever.

Both bounds are consistent (a window's children and the corners it relaxes never have a smaller
key), so a root pops with its final g, and the envelope pruning of SetInit holds in any order
(a piece pruned at a cutline is reached at least as well through the envelope there). Every
candidate GetGoal would use for the goal's cells (a piece on one of their cutlines, a reflex
corner, the start) is ranked as GetGoal ranks it (length x CLAMP at an end of J) on arrival;
the search stops when the queue's smallest key reaches the best rank, since nothing still
queued can beat it. The answer is then GetGoal's closed form over the goal cells' candidates,
gathered in GetGoal's order. A goal in another component of the free space than the start is
answered before any search.

All arrays live in the ``Search`` workspace: each query resets only what the last one touched.
"""

import numpy as np

from cdt_cli.geometry import tolerances as _tol

from cpython.exc cimport PyErr_CheckSignals

from libc.math cimport INFINITY, NAN, fabs, hypot, isfinite, nextafter, sqrt

from cdt_cli.geometry._predicates cimport orient
from cdt_cli.mesh._locate cimport INSIDE, OUTSIDE, CellLocator
from cdt_cli.planning._chain cimport chained, drawn_length, segment
from cdt_cli.planning._envelope cimport CAP, COUNT, START, Pool, nb_max, nb_min, nearest
from cdt_cli.planning._getgoal cimport (
    CLAMP, MAX_UNSEEN, GoalEvaluator, UserResults, answers, closed_form, fill_row, straight,
    trace_into, traced,
)
from cdt_cli.planning._heap cimport Heap, before

from cdt_cli.planning._envelope import aligned_zeros
from cdt_cli.planning._heap import doubled
from cdt_cli.planning._setinit cimport Cone, clip, cone_of, in_cone, in_fan, project

cdef enum:
    # how many cells may hold one point (a corner shared by many cells)
    MAX_CELLS = 64
    # queries between two checks for Ctrl-C in ``Search.lengths`` (a query takes microseconds
    # to a few milliseconds)
    QUERIES_PER_SIGNAL_CHECK = 64
    # longest list of one corner's side in ``taut_fans``; a corner with more loops over its
    # fan's cells instead (bounds the lists' memory for the corners of very large cells)
    FAN_CAP = 48
    # most landmarks a search reads (``set_landmarks``)
    MAX_LANDMARKS = 8

cdef struct Wedge:
    # the taut continuations of a path q -> r at corner r: the points p with
    # side * orient(q, r, p) >= 0 and (unless half) side * orient(r, n, p) <= 0
    double qx, qy, rx, ry, nx, ny
    double e0x, e0y, e1x, e1y  # its edge directions, for clipping cutlines to it
    int side
    bint half


cdef packed struct Window:
    # root r's window [lo, hi] (propagated as [plo, phi]) on cutline c into cell ``cell``:
    # one 48-byte row, written once and read once
    double lo, hi, plo, phi
    int c, cell, r, pad


WINDOW = np.dtype(
    [("lo", "f8"), ("hi", "f8"), ("plo", "f8"), ("phi", "f8"), ("c", "i4"), ("cell", "i4"),
     ("r", "i4"), ("pad", "i4")]
)


cdef enum:
    # query outcomes, as ``planning/result.py`` names them for Python (``STATUSES``)
    FOUND = 0
    UNREACHABLE = 1
    START_NOT_FREE = 2
    GOAL_NOT_FREE = 3

# the outcomes' codes in the compiled search, which tests compare with result.py's
STATUSES = (FOUND, UNREACHABLE, START_NOT_FREE, GOAL_NOT_FREE)


# the most landmarks ``Search.set_landmarks`` takes, for Python
LANDMARKS_MAX = MAX_LANDMARKS

# roots a query settles before its landmarks join in (``landmarks_on``): one that ends sooner
# would spend more on their GetGoals (and their cache lines) than they spare it (on
# dao/den403d, 8 settled roots a query on average, 4 made it slower)
LANDMARKS_AFTER = 8

# ``Search.won`` before any candidate leads (every id is -2 - V or more)
cdef long long NO_CANDIDATE = -(1LL << 62)


cdef class Search(CellLocator):
    """The reusable workspace of point-to-point queries on one map."""
    # the map (CellGraph's arrays, plus what GetGoal's candidates need)
    cdef double[:, ::1] xy  # (V + 1, 2): corners, then the query's start
    cdef const long long[::1] fan_ptr, fan_cells
    # per cell, what a window into it or a root of its fan reads, in one run of ``adj`` from
    # ``adj_at[cell]`` (``cell_runs``): its block, its reflex corners, its edges
    cdef const int[::1] adj_at, adj
    cdef const double[:, ::1] lines
    cdef const double[:, ::1] cut_ab  # (E, 4) the cutlines' end corners
    cdef const int[::1] cell_corners, cell_edge_cut, cutline_cells, component
    cdef const unsigned char[::1] reflex
    # per corner, read together when it is offered a distance, so kept in one row (``corner_rows``):
    # its neighbours on its ring; per side (s = side < 0) the nearer of them (the taut
    # wedge's far edge), at 2 + s; and per side, at 4 + 2 s and 5 + 2 s, the corners where
    # its list's entries nearest that edge lie (``taut_fans``' tips): the reflex corner, the
    # cutline end (-1 for none, -2 for a cutline that may reach the far edge itself); at 8 + s
    # and 9 + s the bounds of its side's rows in ``tr``, at 11 + s and 12 + s in ``te``
    cdef const int[:, ::1] ring
    # per corner and side, what its settling can reach (``taut_fans``): rows (block, reflex
    # corner) and (block, cutline, cell beyond, its block) of its fan
    cdef const int[:, ::1] tr, te
    cdef const unsigned char[::1] wide  # no lists: settling loops over the fan's cells
    cdef double margin, min_width
    cdef Py_ssize_t n
    # roots
    cdef double[::1] g
    cdef int[::1] parent
    cdef long long[::1] walk, anchor  # the answer's chain, start first, and its anchors
    cdef unsigned char[::1] done
    cdef unsigned char[::1] tied  # offered the same g by two roots: not pruned as taut
    cdef unsigned char[::1] queued  # an event of the corner's current g is in the queue
    # per corner: the side its path from its parent bends to at its last strict improvement
    # (``taut_side``; 0: none, the corner continues nowhere; +-2: its wedge is a half-plane)
    cdef signed char[::1] bend
    cdef long long[::1] touched
    cdef Py_ssize_t n_touched
    # the event heap: (key, event), event >= 0 a window, < 0 root -1 - id
    cdef Heap heap
    # the smallest event queued since the last pop, kept out of the heap: the next step
    # usually continues it (a window's child toward the goal has its key), and then it costs
    # no heap push or pop; the heap and this slot pop in the one (key, event) order
    cdef double held_key
    cdef long long held
    cdef bint holding
    cdef Window[::1] win
    cdef Py_ssize_t nwin
    # envelopes and the cutlines they were written on
    cdef Pool pool
    cdef long long[::1] cut_touched
    cdef unsigned char[::1] cut_mark
    cdef Py_ssize_t n_cut_touched
    # the query
    cdef double gx, gy, best
    cdef long long[MAX_CELLS] s_cells
    cdef long long[MAX_CELLS] g_cells
    cdef Py_ssize_t n_s, n_g
    cdef unsigned char[::1] goal_cell  # per cell: 1 for the goal's cells
    cdef unsigned char[::1] goal_corner  # per corner: 1 for the goal cells' reflex corners
    # the bridge tree of the cell graph's blocks (``bridge_blocks``), and the blocks on the
    # query's path in it: the only ones a shortest path enters
    cdef const long long[::1] block, block_parent, block_depth, block_bridge
    cdef unsigned char[::1] on_route
    cdef long long[::1] route
    cdef Py_ssize_t n_route
    # when the route is one chain of blocks (the start's cells in one block, the goal's in
    # one): per block on it, the bridge it is left by toward the goal (-1: none, the goal's
    # block) and a lower bound on the path from that bridge to the goal (``set_exits``)
    cdef long long[::1] exit_cut, chain, chain_back
    cdef double[::1] exit_L
    cdef const double[::1] gap_up  # per block: from its bridge to its parent's (``bridge_gaps``)
    # the answer: its candidate row (rx, ry, g, ax, ay, bx, by, ...), root, entry point
    cdef double[::1] row
    cdef double[:, ::1] work  # its waypoints while they are traced (the root chain and two)
    cdef public long long root
    cdef long long won  # the answer's candidate (``answer_cell``'s ids, or NO_CANDIDATE)
    cdef public double length, via_x, via_y
    cdef public long long settled, windows, pushed, relaxed
    # landmarks (``set_landmarks``): each one's GetGoal (borrowed pointers: ``lm_keep`` holds
    # the objects) and every corner's distance from each, row by corner
    cdef Py_ssize_t n_lm
    cdef void* lm_eval[MAX_LANDMARKS]
    cdef object lm_keep
    cdef const double[:, ::1] lm_d
    cdef double lm_x[MAX_LANDMARKS]  # this query: each landmark's distance to the goal
    cdef const unsigned char[::1] lm_pinch  # per corner: a pinch (``Topology.pinch_corners``)
    cdef bint lm_tried  # this query has reached its ``lm_after``-th root
    cdef bint lm_on  # this query reads them (``landmarks_on``)
    cdef long long lm_after  # once it has settled this many roots
    cdef double[::1] h_lm  # this query: each queued root's landmark bound (``lm_bound``)

    def __init__(
        self, cells_args, graph, topo, double margin, double min_width,
    ):
        CellLocator.__init__(self, *cells_args)
        self.n = len(topo.corners)
        self.xy = np.vstack([graph.xy[: self.n], np.zeros((1, 2))])
        self.fan_ptr, self.fan_cells = graph.fan_ptr, graph.fan_cells
        self.lines = cache_aligned(graph.lines, 8)
        ends = np.asarray(topo.cutlines, dtype=np.int64)
        self.cut_ab = np.ascontiguousarray(
            np.hstack([topo.corners[ends[:, 0]], topo.corners[ends[:, 1]]]), dtype=np.float64
        )
        self.cell_corners = np.ascontiguousarray(topo.cell_corners, dtype=np.int32)
        self.cell_edge_cut = np.ascontiguousarray(topo.cell_edge_cutline, dtype=np.int32)
        self.cutline_cells = np.ascontiguousarray(topo.cutline_cells, dtype=np.int32).reshape(-1)
        self.component = np.ascontiguousarray(topo.cell_component, dtype=np.int32)
        self.reflex = np.ascontiguousarray(topo.corner_reflex, dtype=np.uint8)
        ring_prev, ring_next = topo.ring_neighbours()
        self.margin, self.min_width = margin, min_width
        self.g = np.full(self.n + 1, np.inf)
        self.parent = np.full(self.n + 1, -1, dtype=np.int32)
        self.walk = np.empty(self.n + 1, dtype=np.int64)
        self.anchor = np.empty(self.n + 1, dtype=np.int64)
        self.done = np.zeros(self.n + 1, dtype=np.uint8)
        self.tied = np.zeros(self.n + 1, dtype=np.uint8)
        self.queued = np.zeros(self.n + 1, dtype=np.uint8)
        self.bend = np.zeros(self.n + 1, dtype=np.int8)
        self.touched = np.empty(self.n + 1, dtype=np.int64)
        self.n_touched = 0
        self.heap = Heap(256)
        self.win = np.empty(256, dtype=WINDOW)
        n_cut = len(graph.lines)
        self.pool = Pool(n_cut)
        self.cut_touched = np.empty(max(n_cut, 1), dtype=np.int64)
        self.cut_mark = np.zeros(max(n_cut, 1), dtype=np.uint8)
        self.goal_cell = np.zeros(topo.n_cells, dtype=np.uint8)
        self.goal_corner = np.zeros(self.n, dtype=np.uint8)
        self.block, self.block_parent, self.block_depth, self.block_bridge = bridge_blocks(
            graph.edge_ptr, graph.edge_cut, graph.edge_other
        )
        # a query walks the tree between any two cells of one component: each component's
        # cells must form one tree (adjacent cells share a component, so equal counts suffice)
        if np.count_nonzero(np.asarray(self.block_parent) < 0) != len(np.unique(self.component)):
            raise RuntimeError("the cell graph of a free-space component is not connected")
        self.adj_at, self.adj = cell_runs(
            graph.reflex_ptr, graph.reflex_ids, graph.edge_ptr, graph.edge_cut, graph.edge_other,
            self.block,
        )
        tr_ptr, self.tr, te_ptr, self.te, self.wide, near, tips = taut_fans(
            self.xy, ring_prev, ring_next, self.fan_ptr, self.fan_cells,
            graph.reflex_ptr, graph.reflex_ids, graph.edge_ptr, graph.edge_cut, graph.edge_other,
            self.lines, self.block,
        )
        self.ring = corner_rows(
            np.asarray(self.xy[: self.n]), ring_prev, ring_next, near, tips, tr_ptr, te_ptr
        )
        self.on_route = np.zeros(len(self.block_parent), dtype=np.uint8)
        self.route = np.empty(len(self.block_parent), dtype=np.int64)
        self.n_route = 0
        self.gap_up = bridge_gaps(self.lines, self.block_parent, self.block_bridge)
        self.exit_cut = np.full(len(self.block_parent), -1, dtype=np.int64)
        self.exit_L = np.zeros(len(self.block_parent))
        self.chain = np.empty(len(self.block_parent), dtype=np.int64)
        self.chain_back = np.empty(len(self.block_parent), dtype=np.int64)
        self.row = np.zeros(11)
        self.work = np.empty((self.n + 3, 2))
        self.root = -1
        self.h_lm = np.zeros(self.n + 1)
        self.set_landmarks([], np.zeros((self.n, 0)), np.zeros(self.n, dtype=np.uint8))

    def set_landmarks(
        self, evaluators, const double[:, ::1] dist, const unsigned char[::1] pinch,
        long long after=LANDMARKS_AFTER,
    ):
        """Bound each root's rest of the path by landmarks as well (``lm_bound``):
        ``evaluators`` each landmark's GetGoal (a ``GoalEvaluator`` of an init from it on
        this map), ``dist`` (V, K) every corner's distance from each (inf: unreached),
        ``pinch`` (V,) 1 for a corner at a pinch (a goal there reads none), from the
        ``after``-th root a query settles on (``landmarks_on``). No evaluators: none (the
        bounds of ``h_point`` alone)."""
        cdef Py_ssize_t i, k = len(evaluators)
        keep = list(evaluators)
        # every check before any pointer is written: ``lm_eval`` borrows from ``lm_keep``
        if (k > MAX_LANDMARKS or dist.shape[0] != self.n or dist.shape[1] != k
                or pinch.shape[0] != self.n):
            raise ValueError(f"set_landmarks: at most {MAX_LANDMARKS}, with (V, K) distances")
        if not all(isinstance(e, GoalEvaluator) for e in keep):
            raise TypeError("set_landmarks: each landmark is a GoalEvaluator")
        if after < 1:
            raise ValueError("set_landmarks: after counts settled roots, from 1")
        for i in range(k):
            self.lm_eval[i] = <void*>keep[i]
        self.lm_keep, self.lm_d, self.n_lm, self.lm_after = keep, dist, k, after
        self.lm_pinch = pinch

    @property
    def landmarks(self) -> int:
        """How many landmarks the search reads."""
        return self.n_lm

    @property
    def g_array(self):
        """Root distances of the last query (only its settled chain is meaningful)."""
        return np.asarray(self.g)

    def path(self, double gx, double gy, corners):
        """The waypoints (local frame) of the last query's answer (FOUND) to goal (gx, gy),
        traced as GetGoal traces them (``_getgoal.traced``; ``corners``: the set of corner
        coordinates), from the workspace itself: no array but the path's is made."""
        if self.root < 0:
            raise RuntimeError("the last query found no path")
        return self._trace(gx, gy, corners)

    cdef object _trace(self, double gx, double gy, corners):
        return traced(
            &self.xy[0, 0], &self.parent[0], self.n + 1, self.root, &self.row[0], gx, gy,
            self.via_x, self.via_y, corners, &self.work[0, 0],
        )

    def path_result(self, UserResults out, corners, start, goal):
        """``Map.path``'s common case in one compiled call: a start and a goal of two numbers
        each (``UserResults.local``), the start free and the goal in the free space: the
        ``GoalResult`` that ``Map.path``'s checks give, bit for bit (found, or unreachable);
        else None, and those checks answer (and say why)."""
        cdef double sx, sy, lsx, lsy, x, y, lgx, lgy
        cdef int status
        if not (out.local(start, &sx, &sy, &lsx, &lsy) and out.local(goal, &x, &y, &lgx, &lgy)):
            return None
        with nogil:
            status = self.run(lsx, lsy, lgx, lgy)
        if status == FOUND:
            return out.found(goal, x, y, self._trace(lgx, lgy, corners), self.length)
        if status == UNREACHABLE:
            return out.unreachable(goal, x, y)
        return None

    cdef int push(self, double k, long long ev) except -1 nogil:
        """Queue event ``ev`` with key ``k``: into the held slot when it comes before the
        event held there (which then goes to the heap), else into the heap."""
        self.pushed += 1
        if not self.holding:
            self.holding = True
        elif before(k, ev, self.held_key, self.held):
            self.heap.push(self.held_key, self.held)
        else:
            return self.heap.push(k, ev)
        self.held_key, self.held = k, ev
        return 0

    cdef inline void pop(self, double* k, long long* ev) noexcept nogil:
        """The first event in (key, event) order, from the held slot or the heap (not both
        empty)."""
        if self.holding and (
            self.heap.size == 0
            or before(self.held_key, self.held, self.heap.key[0], self.heap.ids[0])
        ):
            self.holding = False
            k[0], ev[0] = self.held_key, self.held
        else:
            self.heap.pop(k, ev)

    cdef int _grow_windows(self) except -1:
        self.win = doubled(self.win)
        return 0

    # -- candidates and events ------------------------------------------------------------

    cdef inline double rank(
        self, double rx, double ry, double g, double ax, double ay, double bx, double by,
        double* length, double* qx, double* qy,
    ) noexcept nogil:
        """GetGoal's rank (length x penalty) of candidate (r, J = [a, b]) for the goal."""
        cdef double c[11]
        cdef double pen
        fill_row(c, rx, ry, g, ax, ay, bx, by)
        length[0] = closed_form(c, self.gx, self.gy, qx, qy, &pen)
        return length[0] * pen

    cdef inline void offer(
        self, long long cell, long long r, double ax, double ay, double bx, double by
    ) noexcept nogil:
        """Lower the best rank with root r's candidate of goal cell ``cell`` if it
        ``answers`` (one that ``answer`` would turn down must not stop the search before the
        candidate that answers in its place arrives)."""
        cdef double c[11]
        cdef double side[4]
        cdef double pen, qx, qy, k
        fill_row(c, self.xy[r, 0], self.xy[r, 1], self.g[r], ax, ay, bx, by)
        k = closed_form(c, self.gx, self.gy, &qx, &qy, &pen) * pen
        if k < self.best:
            self.root_side(r, side)
            if answers(self, cell, c, side, self.gx, self.gy, qx, qy):
                self.best = k

    cdef inline void offer_point(self, double px, double py, double g) noexcept nogil:
        """``offer`` of a corner or the start of the goal's cells: the one point as J, which
        GetGoal ranks ``straight`` (its end is the root itself: no penalty)."""
        cdef double k = straight(g, px, py, self.gx, self.gy)
        if k < self.best:
            self.best = k

    cdef inline double via(self, long long v, long long r, double d) noexcept nogil:
        """The distance d + |r - v| to corner v through root r (``_chain.segment``'s formula,
        as SetInit's relax sums it; written out, it compiles to fewer instructions here)."""
        cdef double dx = self.xy[v, 0] - self.xy[r, 0], dy = self.xy[v, 1] - self.xy[r, 1]
        return d + sqrt(dx * dx + dy * dy)

    cdef inline bint may_improve(self, long long v, long long r, double d, double* nd) noexcept nogil:
        """Whether root r could offer corner v a distance (``nd``) shorter than its g, or as
        short from another root (a tie): only then do the orientation tests that decide
        whether r reaches it matter."""
        if self.done[v]:
            return False
        nd[0] = self.via(v, r, d)
        # the same distance from the same root again (a cutline's end, offered by the window
        # on each side of it) changes nothing
        return nd[0] < self.g[v] or (nd[0] == self.g[v] and self.parent[v] != r)

    cdef int relax(self, long long v, long long r, double d, double nd, long long b) except -1 nogil:
        """Offer corner v (not settled) the distance nd = ``via(v, r, d)`` through root r, from
        a cell of block b."""
        cdef int q
        self.relaxed += 1
        if nd == self.g[v]:
            # a tie keeps the parent SetInit keeps: the first to settle (roots settle there in
            # (g, id) order and only a strictly shorter offer replaces a parent)
            q = self.parent[v]
            if q != r and not self.one_way(q, r, v):
                self.tied[v] = 1
            if before(d, r, self.g[q], q):
                self.parent[v] = <int>r
            if self.tied[v] and not self.queued[v]:
                self.queue_root(v, b)
            return 0
        if nd < self.g[v]:
            self.tied[v] = 0
            if not isfinite(self.g[v]):
                self.touched[self.n_touched] = v
                self.n_touched += 1
            self.g[v] = nd
            self.parent[v] = <int>r
            if self.goal_corner[v]:
                self.offer_point(self.xy[v, 0], self.xy[v, 1], nd)
            # a corner the path through r cannot bend around waits for no event: settling it
            # would continue nowhere (a later shorter or tied offer queues it again)
            self.queued[v] = 0
            self.bend[v] = self.taut_side(r, v)
            if self.bend[v] and self.reaches(r, v, self.bend[v]):
                self.queue_root(v, b)
        return 0

    cdef inline bint one_way(self, long long q, long long r, long long v) noexcept nogil:
        """Whether roots q and r reach corner v from one direction (on one ray from v, exact):
        then a tie between them leaves v the one taut wedge, and v is not ``tied``."""
        cdef double vx = self.xy[v, 0], vy = self.xy[v, 1]
        cdef double qx = self.xy[q, 0], qy = self.xy[q, 1], rx = self.xy[r, 0], ry = self.xy[r, 1]
        if orient(qx, qy, rx, ry, vx, vy) != 0:
            return False
        if qx != vx and rx != vx:
            return (qx > vx) == (rx > vx)
        if qx == vx and rx == vx and qy != vy and ry != vy:
            return (qy > vy) == (ry > vy)
        return False

    cdef inline int queue_root(self, long long v, long long b) except -1 nogil:
        cdef double h = self.h_point(self.xy[v, 0], self.xy[v, 1], b), k
        if self.lm_on:
            self.h_lm[v] = self.lm_bound(v)
            h = nb_max(h, self.h_lm[v])
        k = self.g[v] + h
        self.queued[v] = 1
        if k < self.best:
            self.push(k, -1 - v)
        return 0

    cdef int window(
        self, long long c, long long cell, long long r, double lo, double hi, double plo,
        double phi,
    ) except -1 nogil:
        """Queue root r's window [lo, hi] (propagated as [plo, phi]) on cutline c into
        ``cell`` (on the route: every caller skips a cell off it before it clips, the cheaper),
        keyed by the shortest path to the goal through it."""
        cdef const double* line = &self.lines[c, 0]
        cdef double length, qx, qy, k
        k = self.rank(
            self.xy[r, 0], self.xy[r, 1], self.g[r], line[0] + lo * line[2],
            line[1] + lo * line[3], line[0] + hi * line[2], line[1] + hi * line[3],
            &length, &qx, &qy,
        )
        if self.lm_on:  # every path through the window passes its root
            length = nb_max(length, self.g[r] + self.h_lm[r])
        if length >= self.best:
            return 0
        if self.nwin == self.win.shape[0]:
            with gil:
                self._grow_windows()
        cdef Window* row = &self.win[self.nwin]
        row.lo, row.hi, row.plo, row.phi = lo, hi, plo, phi
        row.c, row.cell, row.r = <int>c, <int>cell, <int>r
        self.push(length, self.nwin)
        self.nwin += 1
        return 0

    cdef int settle(self, long long r) except -1 nogil:
        """SetInit's settling of root r: its fan's reflex corners, then its first windows,
        both only where a path from r's parent can bend around r's obstacle (``taut_wedge``),
        read from the lists of ``taut_fans`` where the corner has them."""
        cdef Py_ssize_t k
        cdef long long v
        cdef double d = self.g[r], nd
        cdef Wedge wedge
        cdef const Wedge* w = &wedge
        self.done[r] = True
        self.settled += 1
        if r == self.n:
            return self.settle_fan(r, -1, w, 0, self.n_s, &self.s_cells[0])
        if self.tied[r]:  # two parents, bending two ways: every direction stays
            return self.settle_fan(r, -1, w, self.fan_ptr[r], self.fan_ptr[r + 1], &self.fan_cells[0])
        # the side relax found when r got its g from its parent (or none: a stale event of an
        # earlier g); a tie since would have set ``tied``
        if self.bend[r] == 0:
            return 0
        self.taut_wedge(self.parent[r], r, self.bend[r], &wedge)
        if w.half or self.wide[r]:
            return self.settle_fan(
                r, self.parent[r], w, self.fan_ptr[r], self.fan_ptr[r + 1], &self.fan_cells[0]
            )
        cdef const int* row = &self.ring[r, 8 + (self.bend[r] < 0)]
        for k in range(row[0], row[1]):
            v = self.tr[k, 1]
            if (self.on_route[self.tr[k, 0]] and self.may_improve(v, r, d, &nd)
                    and self.in_wedge(w, v)):
                self.relax(v, r, d, nd, self.tr[k, 0])
        for k in range(row[3], row[4]):
            if self.on_route[self.te[k, 0]] and self.on_route[self.te[k, 3]]:
                self.wedge_window(w, self.te[k, 1], self.te[k, 2], r)
        return 0

    cdef int settle_fan(
        self, long long r, long long q, const Wedge* w, Py_ssize_t f0, Py_ssize_t f1,
        const long long* fan,
    ) except -1 nogil:
        """Settling root r by loops over its cells fan[f0:f1]: into wedge w (from parent q),
        or every direction (q < 0)."""
        cdef Py_ssize_t f, k
        cdef long long other, v
        cdef const int* a
        cdef double d = self.g[r], nd
        for f in range(f0, f1):
            a = &self.adj[self.adj_at[fan[f]]]
            if not self.on_route[a[0]]:
                continue
            for k in range(2, 2 + a[1]):
                v = a[k]
                if v != r and self.may_improve(v, r, d, &nd) and (q < 0 or self.in_wedge(w, v)):
                    self.relax(v, r, d, nd, a[0])
        for f in range(f0, f1):
            a = &self.adj[self.adj_at[fan[f]]]
            if not self.on_route[a[0]]:
                continue
            a += 2 + a[1]
            for k in range(1, 1 + 3 * a[0], 3):
                other = a[k + 1]
                if in_fan(fan, f0, f1, other) or not self.on_route[a[k + 2]]:
                    continue
                if q < 0:
                    self.window(a[k], other, r, 0.0, 1.0, 0.0, 1.0)
                else:
                    self.wedge_window(w, a[k], other, r)
        return 0

    cdef inline bint own_cell(self, long long r, long long cell) noexcept nogil:
        """Whether ``cell`` is one of root r's own (the start's cells, a corner's fan), which
        no ray from r comes back into (SetInit's propagation drops such windows too)."""
        if r == self.n:
            return in_fan(&self.s_cells[0], 0, self.n_s, cell)
        return in_fan(&self.fan_cells[0], self.fan_ptr[r], self.fan_ptr[r + 1], cell)

    cdef inline int wedge_window(
        self, const Wedge* w, long long c, long long other, long long r
    ) except -1 nogil:
        """Queue root r's window on the part of cutline c (into ``other``) in its wedge."""
        cdef double ab[2]
        if clip(&self.lines[c, 0], w.rx, w.ry, w.e0x, w.e0y, w.e1x, w.e1y, w.side, ab):
            self.window(
                c, other, r, ab[0], ab[1],
                nb_max(0.0, ab[0] - self.margin), nb_min(1.0, ab[1] + self.margin),
            )
        return 0

    cdef inline bint reaches(self, long long q, long long r, int bend) noexcept nogil:
        """Whether settling corner r, reached from q with ``bend`` (``taut_side``), can relax
        a corner or open a window: its wedge holds one of the side's list entries
        (``taut_fans``), found from the entries nearest the wedge's far edge alone, or it is a
        half-plane (which settling reads beyond the lists)."""
        cdef int side = 1 if bend > 0 else -1
        cdef const int* tip = &self.ring[r, 4 + 2 * (side < 0)]
        cdef double qx, qy, rx, ry
        if self.wide[r] or bend == 2 or bend == -2:
            return True
        qx, qy, rx, ry = self.xy[q, 0], self.xy[q, 1], self.xy[r, 0], self.xy[r, 1]
        # the wedge runs from the ray q -> r round to the far edge: an entry is in it when it
        # is not behind that ray, and the one nearest the far edge is the last to leave it
        if tip[0] >= 0 and side * orient(qx, qy, rx, ry, self.xy[tip[0], 0], self.xy[tip[0], 1]) >= 0:
            return True
        if tip[1] != -1:
            return tip[1] == -2 or not_behind(
                rx - qx, ry - qy, self.xy[tip[1], 0] - rx, self.xy[tip[1], 1] - ry, side
            )
        return False

    cdef inline int taut_side(self, long long q, long long r) noexcept nogil:
        """The side of line q -> r a path from q bends to around corner r's obstacle: the one
        both of r's ring neighbours lie on (a path bending the other way, or at a corner the
        line enters the obstacle at, is shortened by cutting the corner); 0 for none. Twice
        the side when the nearer neighbour lies on the line (the wedge is a half-plane)."""
        cdef long long a = self.ring[r, 0], b = self.ring[r, 1]
        cdef double qx = self.xy[q, 0], qy = self.xy[q, 1], rx = self.xy[r, 0], ry = self.xy[r, 1]
        cdef int sa = orient(qx, qy, rx, ry, self.xy[a, 0], self.xy[a, 1])
        cdef int sb = orient(qx, qy, rx, ry, self.xy[b, 0], self.xy[b, 1])
        cdef int side
        if sa >= 0 and sb >= 0 and sa + sb > 0:
            side = 1
        elif sa <= 0 and sb <= 0 and sa + sb < 0:
            side = -1
        else:
            return 0
        if (sa if self.ring[r, 2 + (side < 0)] == a else sb) == 0:
            return 2 * side
        return side

    cdef void taut_wedge(self, long long q, long long r, int bend, Wedge* w) noexcept nogil:
        """The directions in which a path q -> r continues taut around corner r's obstacle,
        with ``bend`` (``taut_side``): no further than the nearer ring neighbour's edge,
        beyond which lies the obstacle, then ground that a path cutting the corner reaches
        shorter. With the nearer edge on the line itself, the half-plane stays. Computed when
        r settles, not at each improvement of its g."""
        w.side = 1 if bend > 0 else -1
        cdef long long near = self.ring[r, 2 + (w.side < 0)]
        cdef double qx = self.xy[q, 0], qy = self.xy[q, 1], rx = self.xy[r, 0], ry = self.xy[r, 1]
        w.qx, w.qy, w.rx, w.ry = qx, qy, rx, ry
        w.e0x, w.e0y = rx - qx, ry - qy
        w.nx, w.ny = self.xy[near, 0], self.xy[near, 1]
        w.half = bend == 2 or bend == -2
        if w.half:
            w.e1x, w.e1y = qx - rx, qy - ry
        else:
            w.e1x, w.e1y = w.nx - rx, w.ny - ry

    cdef inline bint in_wedge(self, const Wedge* w, long long v) noexcept nogil:
        """Whether corner v lies in the closed wedge (exact orientation tests)."""
        cdef double x = self.xy[v, 0], y = self.xy[v, 1]
        if w.side * orient(w.qx, w.qy, w.rx, w.ry, x, y) < 0:
            return False
        return w.half or w.side * orient(w.rx, w.ry, w.nx, w.ny, x, y) <= 0

    cdef int spread(self, Py_ssize_t w) except -1 nogil:
        """SetInit's step for one window: improve the cutline's envelope, relax the reflex
        corners in the cone, queue the cone's parts on the cell's other cutlines."""
        cdef const Window* row = &self.win[w]
        cdef long long c = row.c, cell = row.cell, r = row.r
        cdef double lo = row.lo, hi = row.hi, plo = row.plo, phi = row.phi
        cdef const double* line = &self.lines[c, 0]
        cdef double rx = self.xy[r, 0], ry = self.xy[r, 1], d = self.g[r], nd
        cdef double u0, u1
        cdef Cone cone
        cdef double ab[2]
        cdef double pq[2]
        cdef Py_ssize_t nwon, i, k
        cdef long long v
        cdef const int* a = &self.adj[self.adj_at[cell]]
        cdef const int* e = a + 2 + a[1]
        self.windows += 1
        nwon = self.pool.improve(c, line, lo, hi, r, &self.xy[0, 0], &self.g[0])
        if nwon == 0:
            return 0
        if not self.cut_mark[c]:
            self.cut_mark[c] = 1
            self.cut_touched[self.n_cut_touched] = c
            self.n_cut_touched += 1
        self.pool.replace(c, r, nwon)
        for i in range(nwon):
            u0 = self.pool.won[i, 0]
            u1 = self.pool.won[i, 1]
            if self.goal_cell[cell]:
                self.offer(cell, r, line[0] + u0 * line[2], line[1] + u0 * line[3],
                           line[0] + u1 * line[2], line[1] + u1 * line[3])
            if not cone_of(line, rx, ry, u0, u1, plo, phi, self.margin, self.min_width, &cone):
                continue
            for k in range(2, 2 + a[1]):
                v = a[k]
                if self.may_improve(v, r, d, &nd) and in_cone(&cone, self.xy[v, 0], self.xy[v, 1]):
                    self.relax(v, r, d, nd, a[0])
            for k in range(1, 1 + 3 * e[0], 3):
                if e[k] == c or not self.on_route[e[k + 2]] or self.own_cell(r, e[k + 1]):
                    continue
                if not project(&self.lines[e[k], 0], rx, ry, &cone, ab, pq):
                    continue
                self.window(e[k], e[k + 1], r, ab[0], ab[1], pq[0], pq[1])
        return 0

    # -- one query ------------------------------------------------------------------------

    cdef void reset(self) noexcept nogil:
        cdef Py_ssize_t i, c, k
        for i in range(self.n_touched):
            self.g[self.touched[i]] = INFINITY
            self.parent[self.touched[i]] = -1
            self.done[self.touched[i]] = 0
            self.tied[self.touched[i]] = 0
            self.queued[self.touched[i]] = 0
        self.n_touched = 0
        for i in range(self.n_cut_touched):
            c = self.cut_touched[i]
            self.cut_mark[c] = 0
            self.pool.sl[4 * c + START] = 0
            self.pool.sl[4 * c + COUNT] = 0
            self.pool.sl[4 * c + CAP] = 0
        self.n_cut_touched = 0
        self.pool.used = 0
        self.pool.dead = 0
        for i in range(self.n_g):
            c = self.g_cells[i]
            self.goal_cell[c] = 0
            for k in range(self.cell_ptr[c], self.cell_ptr[c + 1]):
                self.goal_corner[self.cell_corners[k]] = 0
        for i in range(self.n_route):
            self.on_route[self.route[i]] = 0
        self.n_route = 0
        self.heap.size = 0
        self.holding = False
        self.nwin = 0
        self.settled = 0
        self.windows = 0
        self.pushed = 0
        self.relaxed = 0
        self.root = -1
        self.length = INFINITY
        self.via_x = NAN
        self.via_y = NAN

    cdef Py_ssize_t cells_of(self, double x, double y, long long* out) noexcept nogil:
        """The cells holding (x, y), in GetGoal's order (bucket order, up to the first that
        holds it strictly inside)."""
        cdef Py_ssize_t b, kb, n = 0
        cdef int where
        if not (isfinite(x) and isfinite(y)):
            return 0
        b = self.bucket(x, y)
        for kb in range(self.bucket_ptr[b], self.bucket_ptr[b + 1]):
            where = self.holds(self.bucket_cells[kb], x, y)
            if where != OUTSIDE and n < MAX_CELLS:
                out[n] = self.bucket_cells[kb]
                n += 1
                if where == INSIDE:
                    break
        return n

    cdef bint connected(self) noexcept nogil:
        cdef Py_ssize_t i, j
        for i in range(self.n_s):
            for j in range(self.n_g):
                if self.component[self.s_cells[i]] == self.component[self.g_cells[j]]:
                    return True
        return False

    def query(self, double sx, double sy, double gx, double gy) -> tuple:
        """Search from (sx, sy) to (gx, gy) (local frame): (status, length), status FOUND
        (``length``, ``root``, ``via_x/y``, ``answer_row`` set), UNREACHABLE, START_NOT_FREE or
        GOAL_NOT_FREE, the length inf unless FOUND. Both in one return: a query on a small map
        takes a few microseconds, and each Python step around it shows."""
        cdef int status
        with nogil:
            status = self.run(sx, sy, gx, gy)
        return status, (self.length if status == FOUND else INFINITY)

    def lengths(
        self, const double[:, ::1] starts, const double[:, ::1] goals,
        signed char[::1] status, double[::1] length,
    ):
        """``query`` for each pair (starts[i], goals[i]) (local frame) into ``status`` and
        ``length``, in one compiled loop with no Python between the queries; Ctrl-C is
        serviced every QUERIES_PER_SIGNAL_CHECK queries."""
        cdef Py_ssize_t i, j, n = starts.shape[0]
        cdef int st
        if goals.shape[0] != n or status.shape[0] != n or length.shape[0] != n:
            raise ValueError("lengths: starts, goals, status and length need one row a pair")
        for i in range(0, n, QUERIES_PER_SIGNAL_CHECK):
            PyErr_CheckSignals()
            with nogil:
                for j in range(i, min(i + QUERIES_PER_SIGNAL_CHECK, n)):
                    st = self.run(starts[j, 0], starts[j, 1], goals[j, 0], goals[j, 1])
                    status[j] = st
                    length[j] = self.length if st == FOUND else INFINITY

    def paths(
        self, const double[:, ::1] starts, const double[:, ::1] goals,
        signed char[::1] status, double[::1] length, corners,
    ):
        """``lengths``, with each found pair's waypoints traced as ``path`` traces them
        (local frame): (ptr, xy), pair i's waypoints ``xy[ptr[i]:ptr[i + 1]]`` (none unless
        found). One compiled loop; the tracing holds the GIL (``corners`` is a set)."""
        cdef Py_ssize_t i, n = starts.shape[0], k, room = self.n + 3
        cdef int st
        if goals.shape[0] != n or status.shape[0] != n or length.shape[0] != n:
            raise ValueError("paths: starts, goals, status and length need one row a pair")
        ptr = np.zeros(n + 1, dtype=np.int64)
        cdef long long[::1] p = ptr
        xy = np.empty((max(min(4 * n, 1 << 16), room), 2))  # doubled as it fills
        cdef double[:, ::1] o = xy
        for i in range(n):
            if i % QUERIES_PER_SIGNAL_CHECK == 0:
                PyErr_CheckSignals()
            with nogil:
                st = self.run(starts[i, 0], starts[i, 1], goals[i, 0], goals[i, 1])
            status[i] = st
            length[i] = self.length if st == FOUND else INFINITY
            k = 0
            if st == FOUND:
                if p[i] + room > o.shape[0]:
                    xy = np.concatenate([xy[: p[i]], np.empty((p[i] + room, 2))])
                    o = xy
                k = trace_into(
                    &self.xy[0, 0], &self.parent[0], self.n + 1, self.root, &self.row[0],
                    goals[i, 0], goals[i, 1], self.via_x, self.via_y, corners, &o[p[i], 0],
                )
            p[i + 1] = p[i] + k
        return ptr, xy[: p[n]].copy()

    cdef int run(self, double sx, double sy, double gx, double gy) except -1 nogil:
        cdef Py_ssize_t i, k
        cdef double key
        cdef long long ev
        self.reset()
        self.n_s = self.cells_of(sx, sy, &self.s_cells[0])
        if self.n_s == 0:
            return START_NOT_FREE
        # the start's cells in id order, as SetInit's locator gives them
        self._sort(&self.s_cells[0], self.n_s)
        self.n_g = self.cells_of(gx, gy, &self.g_cells[0])
        if self.n_g == 0:
            return GOAL_NOT_FREE
        if not self.connected():
            self.n_g = 0
            return UNREACHABLE
        for i in range(self.n_s):
            for k in range(self.n_g):
                if self.component[self.s_cells[i]] == self.component[self.g_cells[k]]:
                    self.mark_route(self.block[self.s_cells[i]], self.block[self.g_cells[k]])
        self.gx, self.gy = gx, gy
        self.set_exits()
        self.lm_tried = self.lm_on = False
        self.best = INFINITY
        for i in range(self.n_g):
            self.goal_cell[self.g_cells[i]] = 1
            for k in range(self.cell_ptr[self.g_cells[i]], self.cell_ptr[self.g_cells[i] + 1]):
                if self.reflex[self.cell_corners[k]]:
                    self.goal_corner[self.cell_corners[k]] = 1
            for k in range(self.n_s):
                if self.s_cells[k] == self.g_cells[i]:
                    self.offer_point(sx, sy, 0.0)
        self.xy[self.n, 0] = sx
        self.xy[self.n, 1] = sy
        self.g[self.n] = 0.0
        self.touched[0] = self.n
        self.n_touched = 1
        self.push(self.h_point(sx, sy, self.block[self.s_cells[0]]), -1 - self.n)
        while self.holding or self.heap.size > 0:
            self.pop(&key, &ev)
            if key >= self.best:
                break
            if ev < 0:
                if not self.done[-1 - ev]:
                    self.settle(-1 - ev)
            else:
                self.spread(ev)
            if self.n_lm and not self.lm_tried and self.settled >= self.lm_after:
                self.lm_tried = True
                if not self.goal_at_pinch():
                    self.landmarks_on()
        self.answer()
        return FOUND if self.root >= 0 else UNREACHABLE

    cdef void mark_route(self, long long a, long long b) noexcept nogil:
        """Mark the blocks on the bridge tree's path between blocks a and b (one tree)."""
        while a != b:
            if self.block_depth[a] >= self.block_depth[b]:
                self.route_add(a)
                a = self.block_parent[a]
            else:
                self.route_add(b)
                b = self.block_parent[b]
        self.route_add(a)

    cdef inline void route_add(self, long long b) noexcept nogil:
        if not self.on_route[b]:
            self.on_route[b] = 1
            self.exit_cut[b] = -1
            self.route[self.n_route] = b
            self.n_route += 1

    cdef void set_exits(self) noexcept nogil:
        """The route's exits and their bounds, when the route is one chain of blocks.

        A shortest path leaves each block of the chain by its bridge toward the goal, once,
        so from a point p of block k it is at least h(p) = max(|p - x|, dist(p, E_k) + L_k),
        where E_k is that bridge and L_k = max(dist(E_k, x), dist(E_k, E_k+1) + L_k+1) bounds
        the rest from any point of E_k. h is 1-Lipschitz inside a block and does not fall
        where a path crosses a bridge forward (on E_k, h in block k is max(|p - x|, L_k),
        which L_k's definition keeps below h in block k + 1), so keys built on it stay
        consistent along every path a shortest path can take; a path crossing a bridge
        backward (toward the start) is never shortest. Otherwise every block keeps -1
        (route_add) and the keys the Euclidean bound alone."""
        cdef long long a = self.block[self.s_cells[0]], b = self.block[self.g_cells[0]], u, w, e, x
        cdef Py_ssize_t i, na = 0, nb = 0
        cdef double L, gap
        for i in range(self.n_s):
            if self.block[self.s_cells[i]] != a:
                return
        for i in range(self.n_g):
            if self.block[self.g_cells[i]] != b:
                return
        while a != b:
            if self.block_depth[a] >= self.block_depth[b]:
                self.chain[na] = a
                na += 1
                a = self.block_parent[a]
            else:
                self.chain_back[nb] = b
                nb += 1
                b = self.block_parent[b]
        self.chain[na] = a
        na += 1
        for i in range(nb - 1, -1, -1):
            self.chain[na] = self.chain_back[i]
            na += 1
        for i in range(na - 2, -1, -1):
            u, w = self.chain[i], self.chain[i + 1]
            e = self.block_bridge[u] if self.block_parent[u] == w else self.block_bridge[w]
            L = nearest(&self.lines[e, 0], 0.0, 1.0, self.gx, self.gy)
            if i < na - 2:
                # the gap between w's two bridges on the chain: w's own and a child's, known
                # from the map, or two children's where the chain turns down (once)
                x = self.chain[i + 2]
                if self.block_parent[w] == u:
                    gap = self.gap_up[x]
                elif self.block_parent[w] == x:
                    gap = self.gap_up[u]
                else:
                    gap = seg_seg(&self.lines[e, 0], &self.lines[self.exit_cut[w], 0])
                L = nb_max(L, gap + self.exit_L[w])
            self.exit_cut[u] = e
            self.exit_L[u] = L

    cdef bint goal_at_pinch(self) noexcept nogil:
        """Whether the goal is a pinch corner of its cells: there a path from one wedge does
        not go on into the other, the triangle inequality fails, and the landmarks' bound
        with it (a landmark reaching the goal from one wedge bounds nothing beyond the
        other)."""
        cdef Py_ssize_t i, k
        cdef long long c, v
        for i in range(self.n_g):
            c = self.g_cells[i]
            for k in range(self.cell_ptr[c], self.cell_ptr[c + 1]):
                v = self.cell_corners[k]
                if self.lm_pinch[v] and self.xy[v, 0] == self.gx and self.xy[v, 1] == self.gy:
                    return True
        return False

    cdef int landmarks_on(self) except -1 nogil:
        """Let the landmarks bound this query from now on: each one's distance to the goal,
        the bound of every root reached so far, and every queued event keyed again by the
        larger bound. Keys only rise, and each stays a lower bound on any path through its
        event, so the queue is as if the landmarks had keyed it from the start."""
        cdef Py_ssize_t i, n
        cdef long long ev
        for i in range(self.n_lm):
            self.lm_x[i] = self.landmark_distance(i)
        for i in range(self.n_touched):
            if self.touched[i] != self.n:
                self.h_lm[self.touched[i]] = self.lm_bound(self.touched[i])
        self.h_lm[self.n] = 0.0
        self.lm_on = True
        if self.holding:
            self.held_key = self.rekeyed(self.held_key, self.held)
        n = self.heap.size
        self.heap.size = 0
        for i in range(n):  # pushed back in place: a push writes below i and rises
            ev = self.heap.ids[i]
            self.heap.push(self.rekeyed(self.heap.key[i], ev), ev)
        return 0

    cdef inline double rekeyed(self, double k, long long ev) noexcept nogil:
        """Event ev's key k with the landmarks' bound of its root (a root event's own)."""
        cdef long long r = -1 - ev if ev < 0 else self.win[ev].r
        return nb_max(k, self.g[r] + self.h_lm[r])

    cdef double landmark_distance(self, Py_ssize_t k) noexcept nogil:
        """Landmark k's distance to the goal: its GetGoal's closed form over the goal's cells
        (``best_in_cell``, in GetGoal's order), inf where it reaches none of them."""
        cdef double key = INFINITY, length = INFINITY, qx = NAN, qy = NAN
        cdef long long row = -1
        cdef Py_ssize_t i
        for i in range(self.n_g):
            (<GoalEvaluator>self.lm_eval[k]).best_in_cell(
                self.g_cells[i], self.gx, self.gy, &key, &length, &row, &qx, &qy
            )
        return length

    cdef inline double lm_bound(self, long long v) noexcept nogil:
        """The landmarks' bound on the path from corner v to the goal: the largest
        |d(L, x) - d(L, v)| (no path from v to x is shorter, by the triangle inequality),
        each taken LANDMARK_SLACK x (d(L, x) + d(L, v)) smaller, which covers the rounding of
        both sums; 0 where no landmark reaches both (inf - inf is NaN, and never larger)."""
        cdef Py_ssize_t k
        cdef double h = 0.0, a, b, t
        for k in range(self.n_lm):
            a = self.lm_x[k]
            b = self.lm_d[v, k]
            t = fabs(a - b) - LANDMARK_SLACK * (a + b)
            if t > h:
                h = t
        return h

    cdef inline double h_point(self, double px, double py, long long b) noexcept nogil:
        """The lower bound h (``set_exits``) on the path from (px, py), in block b, to the
        goal. The bridges' part is taken BRIDGE_SLACK smaller: where a path crosses them
        straight it equals that path's length, and computed it can come out an ulp or two
        above the length the candidate computes, which would key the root past the answer
        and leave it unsettled."""
        cdef double dx = px - self.gx, dy = py - self.gy
        cdef double h = sqrt(dx * dx + dy * dy)
        cdef long long e = self.exit_cut[b]
        if e >= 0:
            h = nb_max(h, (nearest(&self.lines[e, 0], 0.0, 1.0, px, py) + self.exit_L[b])
                       * (1.0 - BRIDGE_SLACK))
        return h

    cdef void _sort(self, long long* a, Py_ssize_t n) noexcept nogil:
        cdef Py_ssize_t i, j
        cdef long long t
        for i in range(1, n):
            t = a[i]
            j = i - 1
            while j >= 0 and a[j] > t:
                a[j + 1] = a[j]
                j -= 1
            a[j + 1] = t

    cdef void answer(self) noexcept nogil:
        """GetGoal's closed form over the goal cells' candidates, in GetGoal's order (per
        cell: envelope pieces by side and cutline id, then reflex corners, then the start),
        each cell's winner turned down where it does not ``answers``, as
        ``GoalEvaluator.best_in_cell`` turns it down."""
        cdef double key = INFINITY, key0, length0, via_x0, via_y0
        cdef double side[4]
        cdef long long root0, won0, cell
        cdef long long unseen[MAX_UNSEEN]
        cdef Py_ssize_t i, n_unseen
        self.won = NO_CANDIDATE
        for i in range(self.n_g):
            cell = self.g_cells[i]
            key0, length0, root0, won0 = key, self.length, self.root, self.won
            via_x0, via_y0 = self.via_x, self.via_y
            n_unseen = 0
            self.answer_cell(cell, &key, unseen, 0, False)
            while self.won != won0:
                self.root_side(self.root, side)
                if answers(self, cell, &self.row[0], side, self.gx, self.gy, self.via_x,
                           self.via_y):
                    break
                unseen[n_unseen] = self.won
                n_unseen += 1
                key, self.length, self.root, self.won = key0, length0, root0, won0
                self.via_x, self.via_y = via_x0, via_y0
                if n_unseen == MAX_UNSEEN:
                    self.answer_cell(cell, &key, unseen, 0, True)
                    break
                self.answer_cell(cell, &key, unseen, n_unseen, False)
        if self.root >= 0:
            self.redraw()

    cdef inline void root_side(self, long long q, double* side) noexcept nogil:
        """Root q's ring neighbours as ``into_obstacle`` reads them (NaN: the start, which
        has no obstacle of its own)."""
        if q == self.n:
            side[0] = NAN
        else:
            side[0], side[1] = self.xy[self.ring[q, 0], 0], self.xy[self.ring[q, 0], 1]
            side[2], side[3] = self.xy[self.ring[q, 1], 0], self.xy[self.ring[q, 1], 1]

    cdef void answer_cell(
        self, long long cell, double* key, const long long* unseen, Py_ssize_t n_unseen,
        bint check,
    ) noexcept nogil:
        """``answer``'s ranking of one goal cell's candidates, without those ``unseen``
        (ids: an envelope piece's pool row, -2 - v for corner v, -1 for the start), and with
        ``check`` only of those that ``answers``."""
        cdef Py_ssize_t side, e, k, s, ne, j
        cdef long long c, q, v
        cdef long long cuts[MAX_CELLS]
        cdef long long edges[MAX_CELLS]
        cdef double pa[2]
        cdef double pb[2]
        for side in range(2):
            ne = 0
            for e in range(self.cell_ptr[cell], self.cell_ptr[cell + 1]):
                c = self.cell_edge_cut[e]
                if c >= 0 and self.cutline_cells[2 * c + side] == cell and ne < MAX_CELLS:
                    cuts[ne] = c
                    edges[ne] = e
                    ne += 1
            self._sort_by(cuts, edges, ne)
            for j in range(ne):
                c, e = cuts[j], edges[j]
                s = self.pool.sl[4 * c + START]
                for k in range(s, s + self.pool.sl[4 * c + COUNT]):
                    q = self.pool.proot[k]
                    if orient(
                        self.edge_xy[e, 0], self.edge_xy[e, 1], self.edge_xy[e, 2],
                        self.edge_xy[e, 3], self.xy[q, 0], self.xy[q, 1],
                    ) >= 0:
                        continue  # the root is not strictly beyond the cutline
                    on_cutline(&self.cut_ab[c, 0], self.pool.pt[k, 0], pa)
                    on_cutline(&self.cut_ab[c, 0], self.pool.pt[k, 1], pb)
                    self.consider(key, cell, q, k, pa[0], pa[1], pb[0], pb[1], unseen,
                                  n_unseen, check)
        for k in range(self.cell_ptr[cell], self.cell_ptr[cell + 1]):
            v = self.cell_corners[k]
            if self.reflex[v] and isfinite(self.g[v]):
                self.consider(key, cell, v, -2 - v, self.xy[v, 0], self.xy[v, 1],
                              self.xy[v, 0], self.xy[v, 1], unseen, n_unseen, check)
        for k in range(self.n_s):
            if self.s_cells[k] == cell:
                self.consider(key, cell, self.n, -1, self.xy[self.n, 0], self.xy[self.n, 1],
                              self.xy[self.n, 0], self.xy[self.n, 1], unseen, n_unseen, check)

    cdef void redraw(self) noexcept nogil:
        """The answer's length summed as SetInit + GetGoal sum it, as its path is drawn
        (``_chain.pxd``): the g of each root of its chain summed again from the start over
        the waypoints the path keeps (``chained``; the search sums g through every root, and a
        corner on a wall line that the drawn path passes straight puts an ulp in), then the
        last hop (``drawn_length``). Once per query, not at every offer."""
        cdef Py_ssize_t m = 0, i
        cdef long long r = self.root, v
        cdef double pen, qx, qy  # the entry point, as before: it does not depend on g
        while r >= 0:
            self.walk[m] = r
            m += 1
            r = self.parent[r]
        self.anchor[self.walk[m - 1]] = self.walk[m - 1]
        for i in range(m - 2, -1, -1):
            v, r = self.walk[i], self.walk[i + 1]
            self.g[v] = chained(
                &self.xy[0, 0], &self.g[0], self.anchor[r], r, v, self.via(v, r, self.g[r]),
                &self.anchor[v],
            )
        self.row[2] = self.g[self.root]  # a candidate row's one column that is its g
        cdef double length = closed_form(&self.row[0], self.gx, self.gy, &qx, &qy, &pen)
        r = self.parent[self.root]
        self.length = drawn_length(
            &self.xy[0, 0], &self.parent[0], self.n + 1, &self.g[0], self.root,
            self.xy[r, 0] if r >= 0 else NAN, self.xy[r, 1] if r >= 0 else NAN, &self.row[0],
            self.gx, self.gy, self.via_x, self.via_y, length,
        )

    cdef inline void consider(
        self, double* key, long long cell, long long q, long long id, double ax, double ay,
        double bx, double by, const long long* unseen, Py_ssize_t n_unseen, bint check,
    ) noexcept nogil:
        cdef double c[11]
        cdef double side[4]
        cdef double pen, qx, qy, v, ux, uy
        cdef Py_ssize_t k
        ux = self.gx - self.xy[q, 0]
        uy = self.gy - self.xy[q, 1]
        if self.g[q] + sqrt(ux * ux + uy * uy) >= key[0]:  # as GoalEvaluator.best_in_cell bounds
            return
        fill_row(c, self.xy[q, 0], self.xy[q, 1], self.g[q], ax, ay, bx, by)
        v = closed_form(c, self.gx, self.gy, &qx, &qy, &pen)
        if v * pen >= key[0]:
            return
        for k in range(n_unseen):
            if unseen[k] == id:
                return
        if check:
            self.root_side(q, side)
            if not answers(self, cell, c, side, self.gx, self.gy, qx, qy):
                return
        key[0] = v * pen
        self.won = id
        self.length = v
        self.root = q
        self.via_x = qx
        self.via_y = qy
        for k in range(11):
            self.row[k] = c[k]

    cdef void _sort_by(self, long long* a, long long* b, Py_ssize_t n) noexcept nogil:
        cdef Py_ssize_t i, j
        cdef long long t, u
        for i in range(1, n):
            t, u = a[i], b[i]
            j = i - 1
            while j >= 0 and a[j] > t:
                a[j + 1], b[j + 1] = a[j], b[j]
                j -= 1
            a[j + 1], b[j + 1] = t, u


cdef inline void on_cutline(const double* ab, double t, double* p) noexcept nogil:
    """getgoal._on_cutline for one point of cutline ab = (ax, ay, bx, by): the end itself
    within 4 ulps of it."""
    cdef double ax = ab[0], ay = ab[1], bx = ab[2], by = ab[3]
    cdef double dx = bx - ax, dy = by - ay
    cdef double m = nb_max(nb_max(fabs(ax), fabs(bx)), nb_max(fabs(ay), fabs(by)))
    cdef double ulps = 4 * spacing(m)
    cdef double reach = hypot(dx, dy)
    p[0] = ax + t * dx
    p[1] = ay + t * dy
    if t * reach <= ulps:
        p[0], p[1] = ax, ay
    if (1 - t) * reach <= ulps:
        p[0], p[1] = bx, by


cdef inline double spacing(double x) noexcept nogil:
    return nextafter(x, INFINITY) - x


def corner_rows(xy, ring_prev, ring_next, near, tips, tr_ptr, te_ptr):
    """The rows of ``Search.ring``, one 64-byte line each: a tip (a point of ``taut_fans``, NaN for
    none, an infinite x for an unbounded cutline tip) is the corner at that point (every tip
    is a corner or a cutline's end, which is a corner; coinciding corners are alike here)."""
    at = {(x, y): v for v, (x, y) in reversed(list(enumerate(xy.tolist())))}

    def corner(x, y):
        return -1 if x != x else -2 if not np.isfinite(x) else at[(x, y)]

    tip = [[corner(*t[:2]), corner(*t[2:])] for t in np.asarray(tips).tolist()]
    tip = np.asarray(tip, dtype=np.int32).reshape(-1, 4)
    lists = [p[k : len(p) - 2 + k : 2] for p in (tr_ptr, te_ptr) for k in range(3)]
    rows = np.column_stack([ring_prev, ring_next, near[0::2], near[1::2], tip, *lists])
    return cache_aligned(rows.astype(np.int32), 16)


def cache_aligned(a, Py_ssize_t width):
    """A copy of the 2-D array ``a`` in rows of ``width`` columns (zeros after a's own),
    64-byte aligned (``aligned_zeros``)."""
    a = np.asarray(a)
    out = aligned_zeros(a.shape[0], width, a.dtype)
    out[:, : a.shape[1]] = a
    return out


def cell_runs(const long long[::1] reflex_ptr, const long long[::1] reflex_ids,
              const long long[::1] edge_ptr, const long long[::1] edge_cut,
              const long long[::1] edge_other, const long long[::1] block):
    """Per cell, one run of 32-bit integers: its block, its reflex corners (count, ids), its
    edges (count, then cutline, cell beyond, that cell's block for each). A window into a
    cell reads all of them, and from one place they take a cache line or two instead of one
    from each of five arrays. Returns (the runs' starts, the runs)."""
    cdef Py_ssize_t n = reflex_ptr.shape[0] - 1, cell, k, o = 0
    at_a = np.empty(n, dtype=np.int32)
    adj_a = np.empty(3 * n + reflex_ids.shape[0] + 3 * edge_cut.shape[0], dtype=np.int32)
    cdef int[::1] at = at_a, adj = adj_a
    for cell in range(n):
        at[cell] = <int>o
        adj[o] = <int>block[cell]
        adj[o + 1] = <int>(reflex_ptr[cell + 1] - reflex_ptr[cell])
        o += 2
        for k in range(reflex_ptr[cell], reflex_ptr[cell + 1]):
            adj[o] = <int>reflex_ids[k]
            o += 1
        adj[o] = <int>(edge_ptr[cell + 1] - edge_ptr[cell])
        o += 1
        for k in range(edge_ptr[cell], edge_ptr[cell + 1]):
            adj[o] = <int>edge_cut[k]
            adj[o + 1] = <int>edge_other[k]
            adj[o + 2] = <int>block[edge_other[k]]
            o += 3
    return at_a, adj_a


def bridge_gaps(const double[:, ::1] lines, const long long[::1] parent,
                const long long[::1] bridge):
    """Per block of the bridge tree, the distance from its bridge to its parent's (0 where
    either has none): consecutive bridges of a route, looked up by ``Search.set_exits``."""
    cdef Py_ssize_t b, n = parent.shape[0]
    gap_a = np.zeros(n)
    cdef double[::1] gap = gap_a
    for b in range(n):
        if parent[b] >= 0 and bridge[parent[b]] >= 0:
            gap[b] = seg_seg(&lines[bridge[b], 0], &lines[bridge[parent[b]], 0])
    return gap_a


def bridge_blocks(const long long[::1] edge_ptr, const long long[::1] edge_cut,
                  const long long[::1] edge_other):
    """The cell graph's 2-edge-connected blocks and the tree its bridges make of them.

    A bridge is a cutline whose removal disconnects the free space: a shortest path never
    crosses one twice (the stretch between two crossings is longer than the cutline between
    them), so it enters a block only on the tree path between the start's and the goal's
    blocks. Returns (block of each cell, parent block in its tree, -1 at a root, depth, the
    bridge to the parent, -1 at a root).
    Tarjan's low-link, iterative."""
    cdef Py_ssize_t n = edge_ptr.shape[0] - 1, timer = 0, top, k, i, head, tail
    cdef long long u, v, c, p
    tin_a = np.full(n, -1, dtype=np.int64)
    low_a = np.empty(n, dtype=np.int64)
    pos_a = np.empty(n, dtype=np.int64)
    via_a = np.full(n, -1, dtype=np.int64)  # the cutline of the DFS tree edge into the cell
    up_a = np.full(n, -1, dtype=np.int64)  # the DFS parent cell
    order_a = np.empty(n, dtype=np.int64)
    stack_a = np.empty(n, dtype=np.int64)
    bridge_a = np.zeros(edge_cut.shape[0] and (np.max(edge_cut) + 1), dtype=np.uint8)
    block_a = np.full(n, -1, dtype=np.int64)
    cdef long long[::1] tin = tin_a, low = low_a, pos = pos_a, via = via_a, up = up_a
    cdef long long[::1] order = order_a, stack = stack_a, block = block_a
    cdef unsigned char[::1] bridge = bridge_a
    for i in range(n):
        if tin[i] >= 0:
            continue
        top = 0
        stack[0] = i
        tin[i] = low[i] = timer
        order[timer] = i
        timer += 1
        pos[i] = edge_ptr[i]
        while top >= 0:
            u = stack[top]
            if pos[u] < edge_ptr[u + 1]:
                k = pos[u]
                pos[u] += 1
                c, v = edge_cut[k], edge_other[k]
                if c == via[u]:
                    continue
                if tin[v] < 0:
                    tin[v] = low[v] = timer
                    order[timer] = v
                    timer += 1
                    via[v], up[v], pos[v] = c, u, edge_ptr[v]
                    top += 1
                    stack[top] = v
                elif tin[v] < low[u]:
                    low[u] = tin[v]
            else:
                top -= 1
                if top >= 0:
                    p = stack[top]
                    if low[u] < low[p]:
                        low[p] = low[u]
                    if low[u] > tin[p]:
                        bridge[via[u]] = 1
    # blocks: flood fills that cross no bridge, in DFS order so that a block's first cell is
    # met before any cell of the blocks below it
    cdef Py_ssize_t nb = 0
    for i in range(n):
        u = order[i]
        if block[u] >= 0:
            continue
        block[u] = nb
        head, tail = 0, 1
        stack[0] = u
        while head < tail:
            v = stack[head]
            head += 1
            for k in range(edge_ptr[v], edge_ptr[v + 1]):
                if not bridge[edge_cut[k]] and block[edge_other[k]] < 0:
                    block[edge_other[k]] = nb
                    stack[tail] = edge_other[k]
                    tail += 1
        nb += 1
    parent_a = np.full(nb, -1, dtype=np.int64)
    depth_a = np.zeros(nb, dtype=np.int64)
    link_a = np.full(nb, -1, dtype=np.int64)
    cdef long long[::1] parent = parent_a, depth = depth_a, link = link_a
    for i in range(n):
        u = order[i]
        if via[u] >= 0 and bridge[via[u]]:
            parent[block[u]] = block[up[u]]
            depth[block[u]] = depth[block[up[u]]] + 1
            link[block[u]] = via[u]
    return block_a, parent_a, depth_a, link_a


# An outer cutline of a corner's fan is left out of a side's list only when both its ends lie
# outside the side's widest wedge by more than this angle (radians): the list is a filter that
# keeps every cutline the settling's own clip (rounded) could open a window on, and a corner
# is queued unless its wedge misses every cutline of the list by as much.
cdef double FAN_ANGLE = _tol.FAN_ANGLE
# the bridge bound is taken this much smaller (relative): see ``Search.h_point``
cdef double BRIDGE_SLACK = _tol.BRIDGE_SLACK
# the landmarks' bound is taken this much smaller (relative): see ``Search.lm_bound``
cdef double LANDMARK_SLACK = _tol.LANDMARK_SLACK


def taut_fans(
    const double[:, ::1] xy, const int[::1] ring_prev, const int[::1] ring_next,
    const long long[::1] fan_ptr, const long long[::1] fan_cells,
    const long long[::1] reflex_ptr, const long long[::1] reflex_ids,
    const long long[::1] edge_ptr, const long long[::1] edge_cut, const long long[::1] edge_other,
    const double[:, ::1] lines, const long long[::1] block, Py_ssize_t cap=FAN_CAP,
):
    """What settling each corner r can reach, per side its path bends to.

    A path q -> r bending around r's obstacle to side s continues into the wedge from the
    ray q -> r to the nearer ring neighbour n's edge (``Search.taut_wedge``). Whatever q, that
    wedge lies in the widest one, from the ray m -> r (m the other neighbour) to r -> n: a
    taut q sees both neighbours on one side. Lists 2 r and 2 r + 1 (s = 1, -1) hold the reflex
    corners of r's fan cells in that widest wedge (exact orientation tests), each with its
    cell's block, and the fan's outer cutlines that reach into it, with the cell beyond, in
    the order settling meets them, so that settling with a list does what its loops over the
    fan's cells did, and a corner whose list is empty need not be queued at all. A corner
    with no two distinct ring neighbours, or a list longer than ``cap``, gets none (``wide``).
    ``near`` holds each list's nearer neighbour, and ``tips`` the reflex corner nearest the
    far edge (the wedges that hold any of the list's corners hold that one) and the nearest
    end of its cutlines (a wedge that misses it by FAN_ANGLE misses them all; an infinite x
    when a cutline may reach the far edge itself): a corner whose wedge holds neither is not
    queued. Returns (tr_ptr, tr, te_ptr, te, wide, near, tips)."""
    cdef Py_ssize_t n = fan_ptr.shape[0] - 1, r, f, k, si, j, kr, ke, r0, e0, nr = 0, ne = 0
    cdef long long cell, v, c, a, b, near, far
    cdef int side
    cdef bint fits
    cdef double rx = 0.0, ry = 0.0, ux, uy, vx, vy
    cdef double ends[4]
    cdef Py_ssize_t mr = 0, me = 0, cr, ce
    for r in range(n):  # room for both sides' lists: the fan's rows, up to cap a side
        cr, ce = 0, 0
        for f in range(fan_ptr[r], fan_ptr[r + 1]):
            cr += reflex_ptr[fan_cells[f] + 1] - reflex_ptr[fan_cells[f]]
            ce += edge_ptr[fan_cells[f] + 1] - edge_ptr[fan_cells[f]]
        mr += 2 * min(cr, cap)
        me += 2 * min(ce, cap)
    wide_a = np.zeros(n, dtype=np.uint8)
    near_a = np.full(2 * n, -1, dtype=np.int32)
    tips_a = np.full((2 * n, 4), np.nan)
    cdef int[::1] nears = near_a
    cdef double[:, ::1] tips = tips_a
    cdef long long rtip
    cdef double etx, ety, ax_, ay_, bx_, by_
    tr_ptr_a = np.zeros(2 * n + 1, dtype=np.int64)
    te_ptr_a = np.zeros(2 * n + 1, dtype=np.int64)
    tr_a = np.empty((mr + 1, 2), dtype=np.int32)
    te_a = np.empty((me + 1, 4), dtype=np.int32)
    cdef unsigned char[::1] wide = wide_a
    cdef long long[::1] tr_ptr = tr_ptr_a, te_ptr = te_ptr_a
    cdef int[:, ::1] tr = tr_a, te = te_a
    for r in range(n):
        a, b = ring_prev[r], ring_next[r]
        fits = a >= 0 and b >= 0
        if fits:
            rx, ry = xy[r, 0], xy[r, 1]
            for si in range(2):  # as the wedge picks it, for every corner on a ring
                nears[2 * r + si] = <int>(
                    b if (1 - 2 * si) * orient(rx, ry, xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1]) < 0
                    else a
                )
            fits = orient(rx, ry, xy[a, 0], xy[a, 1], xy[b, 0], xy[b, 1]) != 0
        kr, ke = nr, ne
        for si in range(2):
            if not fits:
                break
            side = 1 - 2 * si
            r0, e0 = nr, ne
            near = nears[2 * r + si]
            far = b if near == a else a
            ux, uy = rx - xy[far, 0], ry - xy[far, 1]  # the ray far -> r, beyond r
            vx, vy = xy[near, 0] - rx, xy[near, 1] - ry  # the nearer edge r -> near
            rtip = -1
            etx = ety = NAN
            for f in range(fan_ptr[r], fan_ptr[r + 1]):
                cell = fan_cells[f]
                for k in range(reflex_ptr[cell], reflex_ptr[cell + 1]):
                    v = reflex_ids[k]
                    if (v != r
                            and side * orient(xy[far, 0], xy[far, 1], rx, ry, xy[v, 0], xy[v, 1]) >= 0
                            and side * orient(rx, ry, xy[near, 0], xy[near, 1], xy[v, 0], xy[v, 1]) <= 0):
                        if nr - r0 >= cap:
                            fits = False
                            break
                        tr[nr, 0] = <int>block[cell]
                        tr[nr, 1] = <int>v
                        nr += 1
                        if rtip < 0 or side * orient(rx, ry, xy[rtip, 0], xy[rtip, 1], xy[v, 0], xy[v, 1]) > 0:
                            rtip = v
                if not fits:
                    break
            for f in range(fan_ptr[r], fan_ptr[r + 1]):
                if not fits:
                    break
                cell = fan_cells[f]
                for k in range(edge_ptr[cell], edge_ptr[cell + 1]):
                    if in_fan(&fan_cells[0], fan_ptr[r], fan_ptr[r + 1], edge_other[k]):
                        continue
                    c = edge_cut[k]
                    ends[0], ends[1] = lines[c, 0], lines[c, 1]
                    ends[2], ends[3] = lines[c, 5], lines[c, 6]
                    if outside(ends, rx, ry, ux, uy, side) or outside(ends, rx, ry, vx, vy, -side):
                        continue
                    if ne - e0 >= cap:
                        fits = False
                        break
                    te[ne, 0] = <int>block[cell]
                    te[ne, 1] = <int>c
                    te[ne, 2] = <int>edge_other[k]
                    te[ne, 3] = <int>block[edge_other[k]]
                    ne += 1
                    if etx != etx or isfinite(etx):
                        etx, ety = nearer_end(ends, rx, ry, vx, vy, side, etx, ety)
            tr_ptr[2 * r + si + 1] = nr
            te_ptr[2 * r + si + 1] = ne
            if rtip >= 0:
                tips[2 * r + si, 0], tips[2 * r + si, 1] = xy[rtip, 0], xy[rtip, 1]
            tips[2 * r + si, 2], tips[2 * r + si, 3] = etx, ety
        if not fits:
            wide[r] = 1
            nr, ne = kr, ke
            tips[2 * r, 0] = tips[2 * r, 2] = tips[2 * r + 1, 0] = tips[2 * r + 1, 2] = NAN
            for j in range(2 * r + 1, 2 * r + 3):
                tr_ptr[j] = nr
                te_ptr[j] = ne
    return tr_ptr_a, tr_a[:nr].copy(), te_ptr_a, te_a[:ne].copy(), wide_a, near_a, tips_a


cdef inline bint not_behind(double ux, double uy, double px, double py, int side) noexcept nogil:
    """Whether the point p (relative to r) lies on the ``side`` of the line through r along u,
    or on its other side by no more than FAN_ANGLE as seen from r."""
    return side * (ux * py - uy * px) >= -FAN_ANGLE * sqrt((ux * ux + uy * uy) * (px * px + py * py))


cdef bint outside(const double* ends, double rx, double ry, double ux, double uy, int side) noexcept nogil:
    """Whether both ends of a segment lie to the -side of the line through r along u, by
    more than FAN_ANGLE as seen from r."""
    return not (
        not_behind(ux, uy, ends[0] - rx, ends[1] - ry, side)
        or not_behind(ux, uy, ends[2] - rx, ends[3] - ry, side)
    )


cdef (double, double) nearer_end(
    const double* ends, double rx, double ry, double vx, double vy, int side, double tx,
    double ty,
) noexcept nogil:
    """The point nearest the far edge r -> r + v of a side's widest wedge among (tx, ty)
    (NaN: none yet) and the ends of the segment; an infinite x when an end is not clearly
    before that edge (by FAN_ANGLE), as the segment may then reach it."""
    cdef Py_ssize_t i
    cdef double px, py
    for i in range(2):
        px, py = ends[2 * i] - rx, ends[2 * i + 1] - ry
        if not_behind(vx, vy, px, py, side):
            return INFINITY, INFINITY
        if tx != tx or side * ((tx - rx) * py - (ty - ry) * px) > 0:
            tx, ty = ends[2 * i], ends[2 * i + 1]
    return tx, ty


cdef inline double seg_seg(const double* e, const double* f) noexcept nogil:
    """The distance between two cutlines (which never cross: one of them is nearest at an
    end)."""
    return nb_min(
        nb_min(nearest(f, 0.0, 1.0, e[0], e[1]), nearest(f, 0.0, 1.0, e[5], e[6])),
        nb_min(nearest(e, 0.0, 1.0, f[0], f[1]), nearest(e, 0.0, 1.0, f[5], f[6])),
    )

