"""The exact encoding set of one cutline: a lower envelope of distance pieces.

On a cutline p(t) = A + t (B - A), t in [0, 1], the optimal distance from the start is
d(p) = min over pieces (t0, t1, r) with t in [t0, t1] of g(r) + |r - p(t)|. Each piece's root r
(the start or a reflex corner) sees its whole interval, so a piece is both a distance and a real
path: the root is the apex of the homotopy class's funnel (the paper's Algorithm 4, solved in
closed form). ``Pool.improve`` answers "where does a new root strictly improve this envelope?"
exactly, splitting at the crossovers of two pieces (at most two per pair).

Envelopes live in one ``Pool`` of plain arrays: ``pt`` (rows (t0, t1)) and ``proot`` (each row's
root); cutline c's pieces, sorted by t0, are rows ``start : start + count`` of its slot of
``cap`` rows, the first three columns of ``slot[c]``. ``Pool.replace`` writes an updated list
past the last slot (``used`` rows so far, the pool doubling when full), then copies it back into
the cutline's slot if it fits, or else keeps it there as the cutline's new slot and counts the
old one as ``dead``. When the dead rows outnumber the live ones the pool is compacted in place
(live slots moved to the front, in storage order), so it holds O(live pieces) rows however many
updates there were, and where a piece is stored never changes its value or its place in its
cutline's list.
A ``line`` is a cutline's row of five doubles: ax, ay, dx, dy, dx^2 + dy^2.
"""

import numpy as np

from libc.math cimport copysign, fabs, isfinite, sqrt, INFINITY
from libc.string cimport memcpy, memmove

from cdt_cli.geometry import tolerances as _tol

# A new root must beat the envelope by this relative margin to replace it: ties are pruned,
# which is exact (a tied point is reached at least as well by the piece already there).
cdef double REL_TOL = _tol.ENVELOPE_REL_TOL
cdef double NEWTON_STEP = _tol.NEWTON_STEP
cdef double QUADRATIC_DEGENERATE = _tol.QUADRATIC_DEGENERATE
cdef double DISCRIMINANT_SLACK = _tol.DISCRIMINANT_SLACK
# A won interval shorter than this (map units) that fits between two pieces of the envelope,
# touching both and tied with both at its ends (to REL_TOL), is a rounding sliver of a
# crossover, not a part of the distance function: it is dropped (see ``Pool._trim``).
cdef double SLIVER = _tol.ENVELOPE_SLIVER


cdef double polish(
    const double* line, double t, double rx, double ry, double gr,
    double qx, double qy, double gq,
) noexcept nogil:
    """Newton steps on the unsquared difference g_r + |r - p| - g_q - |q - p|."""
    cdef double ax = line[0], ay = line[1], dx = line[2], dy = line[3]
    cdef double px, py, dr, dq, dh, step
    cdef int i
    for i in range(4):
        px = ax + t * dx
        py = ay + t * dy
        dr = sqrt((px - rx) * (px - rx) + (py - ry) * (py - ry))
        dq = sqrt((px - qx) * (px - qx) + (py - qy) * (py - qy))
        if dr == 0.0 or dq == 0.0:
            break
        dh = (dx * (px - rx) + dy * (py - ry)) / dr - (dx * (px - qx) + dy * (py - qy)) / dq
        if dh == 0.0:
            break
        step = (gr + dr - gq - dq) / dh
        t -= step
        if fabs(step) < NEWTON_STEP:
            break
    return t


cdef int crossings(
    const double* line, double rx, double ry, double gr, double qx, double qy, double gq,
    double lo, double hi, double* out,
) noexcept nogil:
    """Write the parameters in (lo, hi) where g_r + |r - p| = g_q + |q - p| to ``out``.

    Squaring twice gives a quadratic; its roots lose digits at map coordinates of 1e3-1e4, so
    each is polished by Newton steps on the unsquared difference. A spurious root only adds a
    split point, which the caller classifies by midpoints. Returns how many (0-2), sorted.
    """
    cdef double ax = line[0], ay = line[1], dx = line[2], dy = line[3], a = line[4]
    # |X - p(t)|^2 = a t^2 + b t + c with b = -2 D.(X - A), c = |X - A|^2
    cdef double br = -2.0 * (dx * (rx - ax) + dy * (ry - ay))
    cdef double cr = (rx - ax) * (rx - ax) + (ry - ay) * (ry - ay)
    cdef double bq = -2.0 * (dx * (qx - ax) + dy * (qy - ay))
    cdef double cq = (qx - ax) * (qx - ax) + (qy - ay) * (qy - ay)
    cdef double k = gq - gr
    cdef double m = br - bq
    cdef double n = cr - cq - k * k
    cdef double cand[2]
    cdef double k4, qa, qb, qc, disc, s, w, t, span, tmp
    cdef int nc = 0, found = 0, i
    if k == 0.0:
        if m != 0.0:
            cand[0] = -n / m
            nc = 1
    else:
        k4 = 4.0 * k * k
        qa = m * m - k4 * a
        qb = 2.0 * m * n - k4 * bq
        qc = n * n - k4 * cq
        if fabs(qa) <= QUADRATIC_DEGENERATE * (fabs(qb) + fabs(qc)):
            if qb != 0.0:
                cand[0] = -qc / qb
                nc = 1
        else:
            disc = qb * qb - 4.0 * qa * qc
            if disc >= 0.0:
                s = sqrt(disc)
                w = -0.5 * (qb + copysign(s, qb))
                if w != 0.0:
                    cand[0] = w / qa
                    cand[1] = qc / w
                    nc = 2
                else:
                    cand[0] = 0.0
                    nc = 1
            elif disc > -DISCRIMINANT_SLACK * qb * qb:
                cand[0] = -qb / (2.0 * qa)
                nc = 1
    span = hi - lo
    for i in range(nc):
        t = cand[i]
        if not isfinite(t) or t < lo - span or t > hi + span:
            continue
        t = polish(line, t, rx, ry, gr, qx, qy, gq)
        if lo < t < hi:
            out[found] = t
            found += 1
    if found == 2 and out[1] < out[0]:
        tmp = out[0]
        out[0] = out[1]
        out[1] = tmp
    return found


cdef inline Py_ssize_t add(
    double* won, Py_ssize_t nwon, double u0, double u1
) noexcept nogil:
    """Append [u0, u1] to the sorted won list, merging with the last interval."""
    if u1 <= u0:
        return nwon
    if nwon > 0 and won[2 * (nwon - 1) + 1] >= u0:
        won[2 * (nwon - 1) + 1] = nb_max(won[2 * (nwon - 1) + 1], u1)
        return nwon
    won[2 * nwon] = u0
    won[2 * nwon + 1] = u1
    return nwon + 1


cdef inline Py_ssize_t emit_won(
    double* pt, long long* proot, Py_ssize_t out, const double* won,
    Py_ssize_t* w, Py_ssize_t nwon, double upto, long long r,
) noexcept nogil:
    """Write the won intervals that start at or before ``upto`` (in order) for root ``r``."""
    while w[0] < nwon and won[2 * w[0]] <= upto:
        pt[2 * out] = won[2 * w[0]]
        pt[2 * out + 1] = won[2 * w[0] + 1]
        proot[out] = r
        out += 1
        w[0] += 1
    return out


def aligned_zeros(Py_ssize_t rows, Py_ssize_t width, dtype):
    """A zeroed (rows, width) array whose first row starts on a 64-byte boundary, so that a
    row of 32 or 64 bytes takes one cache line, not two where it would straddle them."""
    dtype = np.dtype(dtype)
    raw = np.zeros(rows * width + 64 // dtype.itemsize, dtype=dtype)
    skip = (-raw.__array_interface__["data"][0] % 64) // dtype.itemsize
    return raw[skip : skip + rows * width].reshape(rows, width)


cdef class Pool:
    def __init__(self, Py_ssize_t n_cut):
        cdef Py_ssize_t cap = 4 * n_cut + 16
        self.pt = np.empty((cap, 2))
        self.proot = np.empty(cap, dtype=np.int64)
        # rows of 32 bytes, 64-byte aligned: one cache line holds two cutlines' slots
        self.slot = aligned_zeros(n_cut, 4, np.int64)
        self.sl = &self.slot[0, 0] if n_cut else NULL
        self.used = 0
        self.dead = 0
        self.live = 0
        self.won = np.empty((16, 2))

    cdef Py_ssize_t improve(
        self, Py_ssize_t c, const double* line, double lo, double hi, Py_ssize_t r,
        const double* xy, const double* g,
    ) except -1 nogil:
        """Where root ``r`` strictly improves cutline ``c``'s envelope on [lo, hi].

        Writes the won intervals (sorted, merged) to ``won`` and returns how many. The envelope
        is not changed here (see ``replace``). ``xy`` (rows of x, y) and ``g`` hold every root's
        position and distance: raw pointers, as a memoryview argument is a struct copied at
        every call.
        """
        cdef double rx = xy[2 * r], ry = xy[2 * r + 1], gr = g[r]
        cdef Py_ssize_t nwon = 0, s = self.sl[4 * c + START], n = self.sl[4 * c + COUNT], k, i, q
        cdef int nc
        cdef double cursor = lo, t0, t1, s0, s1, qx, qy, gq, new_hi, old_hi, u0, u1, tm, new, old
        cdef double cuts[4]
        cdef double tmp[2]
        if self.won.shape[0] < 3 * n + 4:
            with gil:
                self.won = np.empty((3 * n + 4, 2))
        cdef double* won = &self.won[0, 0]  # rows of (u0, u1); a pointer, not a memoryview
        if n == 0:  # nothing here yet: the root wins all of it (no sliver to trim)
            return add(won, 0, lo, hi)
        for k in range(self.ending_after(s, s + n, lo), s + n):
            t0 = self.pt[k, 0]
            t1 = self.pt[k, 1]
            q = self.proot[k]
            if t1 <= lo:
                continue
            if t0 >= hi:
                break
            if t0 > cursor:
                nwon = add(won, nwon, cursor, t0)
            s0 = nb_max(t0, lo)
            s1 = nb_min(t1, hi)
            if s1 > s0:
                qx = xy[2 * q]
                qy = xy[2 * q + 1]
                gq = g[q]
                # both distances are convex along the line: bound them before solving crossings
                new_hi = gr + nb_max(dist(line, s0, rx, ry), dist(line, s1, rx, ry))
                old_hi = gq + nb_max(dist(line, s0, qx, qy), dist(line, s1, qx, qy))
                if gr + nearest(line, s0, s1, rx, ry) >= old_hi:
                    cursor = nb_max(cursor, t1)
                    continue
                if new_hi < (gq + nearest(line, s0, s1, qx, qy)) * (1 - REL_TOL):
                    nwon = add(won, nwon, s0, s1)
                    cursor = nb_max(cursor, t1)
                    continue
                nc = crossings(line, rx, ry, gr, qx, qy, gq, s0, s1, tmp)
                cuts[0] = s0
                for i in range(nc):
                    cuts[i + 1] = tmp[i]
                cuts[nc + 1] = s1
                for i in range(nc + 1):
                    u0 = cuts[i]
                    u1 = cuts[i + 1]
                    tm = 0.5 * (u0 + u1)
                    new = gr + dist(line, tm, rx, ry)
                    old = gq + dist(line, tm, qx, qy)
                    if new < old - REL_TOL * old:
                        nwon = add(won, nwon, u0, u1)
            cursor = nb_max(cursor, t1)
        if cursor < hi:
            nwon = add(won, nwon, cursor, hi)
        if nwon == 0:
            return 0
        return self._trim(c, line, rx, ry, gr, xy, g, nwon)

    cdef Py_ssize_t _trim(
        self, Py_ssize_t c, const double* line, double rx, double ry, double gr,
        const double* xy, const double* g, Py_ssize_t nwon,
    ) noexcept nogil:
        """Drop the won intervals that are rounding slivers; returns how many are left.

        A won interval [u0, u1] shorter than SLIVER goes when the envelope after the update
        would have a piece of another root ending exactly at u0 and one starting exactly at
        u1, each tied with the new root there (within REL_TOL). In exact arithmetic the two
        pieces meet (a crossover, or two windows' ends on one shadow line) and the new root
        does not beat them; computed, their ends miss each other by rounding and the new root
        fills the gap or undercuts the crossover by an ulp. Dropping the sliver keeps every
        stored piece visible from its root (no piece is stretched over it), changes the
        distance function by rounding only, and the neighbours' propagated windows, widened
        by MARGIN, already cover it."""
        cdef double* won = &self.won[0, 0]
        cdef double eps = SLIVER / sqrt(line[4])
        cdef Py_ssize_t s = self.sl[4 * c + START], e = s + self.sl[4 * c + COUNT]
        cdef Py_ssize_t k = s, j, i, m = 0
        cdef double u0, u1
        cdef long long left, right
        for i in range(nwon):
            u0 = won[2 * i]
            u1 = won[2 * i + 1]
            if (u1 - u0) < eps:
                k = self.ending_after(k, e, u0)
                # the old pieces that reach u0 from the left and u1 from the right: what
                # would border the sliver after the update (won intervals never touch)
                left = -1
                right = -1
                if k < e and self.pt[k, 0] < u0 <= self.pt[k, 1]:
                    left = k
                j = k
                while j < e and self.pt[j, 0] < u1:
                    j += 1
                if j > s and self.pt[j - 1, 0] < u1 < self.pt[j - 1, 1]:
                    right = j - 1
                elif j < e and self.pt[j, 0] == u1:
                    right = j
                if (
                    left >= 0 and right >= 0
                    and self._tied(left, line, u0, rx, ry, gr, xy, g)
                    and self._tied(right, line, u1, rx, ry, gr, xy, g)
                ):
                    continue
            won[2 * m] = u0
            won[2 * m + 1] = u1
            m += 1
        return m

    cdef Py_ssize_t ending_after(self, Py_ssize_t s, Py_ssize_t e, double x) noexcept nogil:
        """The first row k of s..e-1 with t1 >= x (pieces are sorted and disjoint, so their
        ends are sorted too): a binary search, so that an update costs the rows it touches."""
        cdef Py_ssize_t mid
        while s < e:
            mid = (s + e) >> 1
            if self.pt[mid, 1] < x:
                s = mid + 1
            else:
                e = mid
        return s

    cdef bint _tied(
        self, Py_ssize_t k, const double* line, double t, double rx, double ry, double gr,
        const double* xy, const double* g,
    ) noexcept nogil:
        """Whether the new root's distance at t is no better than piece k's (to REL_TOL)."""
        cdef long long q = self.proot[k]
        cdef double old = g[q] + dist(line, t, xy[2 * q], xy[2 * q + 1])
        cdef double new = gr + dist(line, t, rx, ry)
        return new >= old - REL_TOL * old

    cdef int replace(self, Py_ssize_t c, long long r, Py_ssize_t nwon) except -1 nogil:
        """Cut the won intervals out of cutline c's envelope and insert them for root ``r``.

        Only the rows that a won interval overlaps change (found by binary search): their new
        rows are written past the last slot (doubling the pool when full); if the new list
        fits the cutline's slot the rows after them shift in place (memmove) and the new rows
        are copied in, else the whole list moves to a new slot there and the old one counts
        as dead; the pool is compacted when it is mostly dead rows. The pieces are disjoint
        and so are the won intervals, so a won interval starts inside at most one piece and
        splits off at most one extra fragment: the new list has at most n + 2 nwon rows.
        """
        cdef Py_ssize_t s, n = self.sl[4 * c + COUNT], out, out0, w, k, i, m, lo_k, hi_k, e, mm, ns
        # room for the new rows past the last slot, and for the headroom of a new slot there
        cdef Py_ssize_t need = self.used + 2 * (n + 2 * nwon) + 4
        cdef double t0, t1, cur, u0, u1
        cdef long long q
        if need > self.pt.shape[0]:
            with gil:
                # a full pool that is a quarter dead is compacted rather than doubled
                if 4 * self.dead > self.used and self.dead > self.slot.shape[0] + 4096:
                    self._compact()
                    need = self.used + 2 * (n + 2 * nwon) + 4
                if need > self.pt.shape[0]:
                    self._grow(max(2 * self.pt.shape[0], need))
        s = self.sl[4 * c + START]
        e = s + n
        # pointers, not memoryviews: a memoryview local is acquired and released atomically
        cdef double* pt = &self.pt[0, 0]
        cdef const double* won = &self.won[0, 0]
        cdef long long* proot = &self.proot[0]
        if n == 0 and self.sl[4 * c + CAP] == 0:
            # a first list: the won rows go straight to a new slot past the last one (as
            # below, with nothing to keep around them)
            w = 0
            emit_won(pt, proot, self.used, won, &w, nwon, INFINITY, r)
            self.live += nwon
            self.sl[4 * c + COUNT] = nwon
            self.sl[4 * c + START] = self.used
            self.sl[4 * c + CAP] = nwon + nwon // 2 + 2
            self.used += self.sl[4 * c + CAP]
            return self._reclaim()
        # rows lo_k..hi_k-1 overlap a won interval; those before and after stay as they are
        lo_k = self.ending_after(s, e, won[0])
        while lo_k < e and pt[2 * lo_k + 1] <= won[0]:
            lo_k += 1
        hi_k = self.ending_after(lo_k, e, won[2 * (nwon - 1) + 1])
        if hi_k < e and pt[2 * hi_k] < won[2 * (nwon - 1) + 1]:
            hi_k += 1
        out0 = self.used + (lo_k - s)
        out = out0
        w = 0  # next won interval to emit (merged in by t0)
        for k in range(lo_k, hi_k):
            t0 = pt[2 * k]
            t1 = pt[2 * k + 1]
            q = proot[k]
            cur = t0
            for i in range(w, nwon):
                u0 = won[2 * i]
                u1 = won[2 * i + 1]
                if u0 >= t1:
                    break
                if u1 <= cur:
                    continue
                if u0 > cur:
                    out = emit_won(pt, proot, out, won, &w, nwon, cur, r)
                    pt[2 * out] = cur
                    pt[2 * out + 1] = u0
                    proot[out] = q
                    out += 1
                cur = nb_max(cur, u1)
            if cur < t1:
                out = emit_won(pt, proot, out, won, &w, nwon, cur, r)
                pt[2 * out] = cur
                pt[2 * out + 1] = t1
                proot[out] = q
                out += 1
        out = emit_won(pt, proot, out, won, &w, nwon, INFINITY, r)
        mm = out - out0
        ns = e - hi_k
        m = (lo_k - s) + mm + ns
        self.live += m - n
        self.sl[4 * c + COUNT] = m
        if m <= self.sl[4 * c + CAP]:
            if ns and mm != hi_k - lo_k:
                memmove(&pt[2 * (lo_k + mm)], &pt[2 * hi_k], ns * 2 * sizeof(double))
                memmove(&proot[lo_k + mm], &proot[hi_k], ns * sizeof(long long))
            if mm:
                memcpy(&pt[2 * lo_k], &pt[2 * out0], mm * 2 * sizeof(double))
                memcpy(&proot[lo_k], &proot[out0], mm * sizeof(long long))
            return 0
        if lo_k > s:
            memcpy(&pt[2 * self.used], &pt[2 * s], (lo_k - s) * 2 * sizeof(double))
            memcpy(&proot[self.used], &proot[s], (lo_k - s) * sizeof(long long))
        if ns:
            memcpy(&pt[2 * out], &pt[2 * hi_k], ns * 2 * sizeof(double))
            memcpy(&proot[out], &proot[hi_k], ns * sizeof(long long))
        self.dead += self.sl[4 * c + CAP]
        self.sl[4 * c + START] = self.used
        # a list that outgrew its slot is likely to grow again: half as much again in
        # headroom, so a growing list moves O(log) times, not at every update
        self.sl[4 * c + CAP] = m + m // 2 + 2
        self.used += self.sl[4 * c + CAP]
        return self._reclaim()

    cdef inline int _reclaim(self) except -1 nogil:
        """Compact once the dead rows outnumber the live ones (and the cutlines, so that the
        sort in _compact is paid for by the rows it frees)."""
        if self.dead > self.used - self.dead and self.dead > self.slot.shape[0] + 4096:
            with gil:
                self._compact()
        return 0

    cdef int _compact(self) except -1:
        """Move every live slot to the front, in storage order (so no slot is overwritten
        before it has moved), trimming each to its pieces."""
        cdef long long[::1] order = np.argsort(np.asarray(self.slot)[:, 0], kind="stable")
        cdef double[:, ::1] pt = self.pt
        cdef long long[::1] proot = self.proot
        cdef Py_ssize_t j, k, c, s, m, o = 0
        with nogil:
            for j in range(order.shape[0]):
                c = order[j]
                s = self.sl[4 * c + START]
                m = self.sl[4 * c + COUNT]
                if s != o:
                    for k in range(m):
                        pt[o + k, 0] = pt[s + k, 0]
                        pt[o + k, 1] = pt[s + k, 1]
                        proot[o + k] = proot[s + k]
                self.sl[4 * c + START] = o
                self.sl[4 * c + CAP] = m
                o += m
        self.used = o
        self.dead = 0
        return 0

    cdef int _grow(self, Py_ssize_t cap) except -1:
        pt = np.empty((cap, 2))
        proot = np.empty(cap, dtype=np.int64)
        pt[: self.used] = self.pt[: self.used]
        proot[: self.used] = self.proot[: self.used]
        self.pt = pt
        self.proot = proot
        return 0

    def pieces(self):
        """(piece_ptr, piece_t, piece_root): every cutline's envelope, in cutline order."""
        cdef Py_ssize_t n_cut = self.slot.shape[0], c, k, s, o = 0
        cdef long long total = 0
        for c in range(n_cut):
            total += self.sl[4 * c + COUNT]
        piece_ptr_a = np.zeros(n_cut + 1, dtype=np.int64)
        piece_t_a = np.empty((total, 2))
        piece_root_a = np.empty(total, dtype=np.int64)
        cdef long long[::1] piece_ptr = piece_ptr_a, piece_root = piece_root_a
        cdef double[:, ::1] piece_t = piece_t_a
        with nogil:
            for c in range(n_cut):
                s = self.sl[4 * c + START]
                for k in range(s, s + self.sl[4 * c + COUNT]):
                    piece_t[o, 0] = self.pt[k, 0]
                    piece_t[o, 1] = self.pt[k, 1]
                    piece_root[o] = self.proot[k]
                    o += 1
                piece_ptr[c + 1] = o
        return piece_ptr_a, piece_t_a, piece_root_a
