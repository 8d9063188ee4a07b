"""SetInit's propagation: a Dijkstra over roots whose settling sends windows through the cells
(see cdt_cli/planning/setinit.py for the method, cdt_cli/planning/_envelope.pyx for the envelopes it fills).

The window stack is an array grown here by doubling; the root heap (``_heap.pyx``) is the binary
heap of Python's heapq, entries (g, root) ordered as tuples, so roots settle in the same order.
"""

import numpy as np

from cdt_cli.planning._chain cimport chained, segment
from cdt_cli.planning._envelope cimport Pool, nb_max, nb_min
from cdt_cli.planning._heap cimport Heap

from cdt_cli.geometry.tolerances import CHAIN_GATE as _CHAIN_GATE
from cdt_cli.planning._heap import doubled

cdef double CHAIN_GATE = _CHAIN_GATE


cdef class Roots:
    """Root distances, parents, anchors (``_chain.pxd``), settled flags and the heap of
    candidate (g, root) entries."""
    cdef const double[:, ::1] xy
    cdef double[::1] g
    cdef long long[::1] parent
    cdef long long[::1] anchor
    cdef unsigned char[::1] done
    cdef Heap heap

    def __init__(self, const double[:, ::1] xy, double[::1] g, long long[::1] parent):
        self.xy, self.g, self.parent = xy, g, parent
        self.anchor = np.arange(len(g), dtype=np.int64)
        self.done = np.zeros(len(g), dtype=np.uint8)
        self.heap = Heap(len(g))

    cdef int relax(self, long long v, long long r, double d) except -1 nogil:
        """Offer corner v the distance d + |r - v| through root r, summed over the kept
        waypoints (``chained``; a segment's length is ``segment`` everywhere a length is
        reported: GetGoal, homotopy.path_length)."""
        if self.done[v]:
            return 0
        cdef double nd = d + segment(self.xy[r, 0], self.xy[r, 1], self.xy[v, 0], self.xy[v, 1])
        cdef long long a
        if nd * (1.0 - CHAIN_GATE) >= self.g[v]:
            return 0
        nd = chained(&self.xy[0, 0], &self.g[0], self.anchor[r], r, v, nd, &a)
        if nd < self.g[v]:
            self.g[v] = nd
            self.parent[v] = r
            self.anchor[v] = a
            self.heap.push(nd, v)
        return 0


cdef class Windows:
    """The stack of windows still to propagate: (cutline, cell entered) and (lo, hi, plo, phi)."""
    cdef long long[:, ::1] i
    cdef double[:, ::1] f
    cdef Py_ssize_t size

    def __init__(self):
        self.i = np.empty((64, 2), dtype=np.int64)
        self.f = np.empty((64, 4))
        self.size = 0

    cdef int push(
        self, long long c, long long cell, double lo, double hi, double plo, double phi
    ) except -1 nogil:
        cdef Py_ssize_t sp = self.size
        if sp == self.i.shape[0]:
            with gil:
                self._grow()
        self.i[sp, 0] = c
        self.i[sp, 1] = cell
        self.f[sp, 0] = lo
        self.f[sp, 1] = hi
        self.f[sp, 2] = plo
        self.f[sp, 3] = phi
        self.size = sp + 1
        return 0

    cdef int _grow(self) except -1:
        self.i, self.f = doubled(self.i), doubled(self.f)
        return 0


def propagate(
    const double[:, ::1] xy,
    const long long[::1] start_ptr,
    const long long[::1] start_cells,
    const long long[::1] reflex_ptr,
    const long long[::1] reflex_ids,
    const long long[::1] edge_ptr,
    const long long[::1] edge_cut,
    const long long[::1] edge_other,
    const long long[::1] fan_ptr,
    const long long[::1] fan_cells,
    const double[:, ::1] lines,
    double margin,
    double min_width,
    long long max_pieces,
):
    """Dijkstra over roots; settling a root propagates its windows through the cells.

    Roots n..n+K-1 are the K starts (start k lies in ``start_cells[start_ptr[k]:...]``).
    Returns g, parent, piece_ptr, piece_t, piece_root and the counts (roots settled, windows,
    envelope updates); None instead of the envelopes once they hold more than ``max_pieces``
    pieces (checked at every update, so memory stays bounded by the budget).
    """
    cdef Py_ssize_t n_starts = start_ptr.shape[0] - 1
    cdef Py_ssize_t n = xy.shape[0] - n_starts
    cdef Py_ssize_t n_cut = lines.shape[0]
    g_a = np.full(n + n_starts, np.inf)
    g_a[n:] = 0.0
    parent_a = np.full(n + n_starts, -1, dtype=np.int64)
    counts_a = np.zeros(3, dtype=np.int64)
    cdef long long[::1] counts = counts_a
    cdef Roots roots = Roots(xy, g_a, parent_a)
    cdef Pool pool = Pool(n_cut)
    cdef Windows stack = Windows()
    cdef const long long* fan
    cdef const double* line
    cdef double ab[2]
    cdef double pq[2]
    cdef double d, rx, ry, lo, hi, plo, phi, u0, u1
    cdef Cone cone
    cdef long long r, v, c, c2, cell, other
    cdef Py_ssize_t nwon, w, k, j, f, sp, f0, f1
    for j in range(n_starts):
        roots.heap.push(0.0, n + j)
    with nogil:
        while roots.heap.size > 0:
            roots.heap.pop(&d, &r)
            if roots.done[r] or d > roots.g[r]:
                continue
            roots.done[r] = True
            counts[0] += 1
            rx = xy[r, 0]
            ry = xy[r, 1]
            if r >= n:
                f0 = start_ptr[r - n]
                f1 = start_ptr[r - n + 1]
                fan = &start_cells[0]
            else:
                f0 = fan_ptr[r]
                f1 = fan_ptr[r + 1]
                fan = &fan_cells[0]
            for f in range(f0, f1):
                cell = fan[f]
                for k in range(reflex_ptr[cell], reflex_ptr[cell + 1]):
                    v = reflex_ids[k]
                    if v != r:
                        roots.relax(v, r, d)
            for f in range(f0, f1):
                cell = fan[f]
                for k in range(edge_ptr[cell], edge_ptr[cell + 1]):
                    other = edge_other[k]
                    if in_fan(fan, f0, f1, other):
                        continue
                    stack.push(edge_cut[k], other, 0.0, 1.0, 0.0, 1.0)
            while stack.size > 0:
                stack.size -= 1
                sp = stack.size
                c = stack.i[sp, 0]
                cell = stack.i[sp, 1]
                lo = stack.f[sp, 0]
                hi = stack.f[sp, 1]
                plo = stack.f[sp, 2]
                phi = stack.f[sp, 3]
                counts[1] += 1
                line = &lines[c, 0]
                nwon = pool.improve(c, line, lo, hi, r, &xy[0, 0], &roots.g[0])
                if nwon == 0:
                    continue
                counts[2] += 1
                pool.replace(c, r, nwon)
                if pool.live > max_pieces:
                    stack.size = 0
                    roots.heap.size = 0
                    break
                for w in range(nwon):
                    u0 = pool.won[w, 0]
                    u1 = pool.won[w, 1]
                    if not cone_of(line, rx, ry, u0, u1, plo, phi, margin, min_width, &cone):
                        continue
                    for k in range(reflex_ptr[cell], reflex_ptr[cell + 1]):
                        v = reflex_ids[k]
                        if in_cone(&cone, xy[v, 0], xy[v, 1]):
                            roots.relax(v, r, d)
                    for k in range(edge_ptr[cell], edge_ptr[cell + 1]):
                        c2 = edge_cut[k]
                        # no ray from r comes back into a cell of r's own (convex, holding
                        # r): such a window is an artefact of rounding and margins, and
                        # written first on a cutline it would prune r's real one there
                        if c2 == c or in_fan(fan, f0, f1, edge_other[k]):
                            continue
                        if not project(&lines[c2, 0], rx, ry, &cone, ab, pq):
                            continue
                        stack.push(c2, edge_other[k], ab[0], ab[1], pq[0], pq[1])
    if pool.live > max_pieces:
        return None
    piece_ptr, piece_t, piece_root = pool.pieces()
    return g_a, parent_a, piece_ptr, piece_t, piece_root, counts_a
