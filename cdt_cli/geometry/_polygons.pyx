"""Boundary tracing of a free-pixel mask along pixel corners (see ``polygons``).

One pass over the horizontal boundary edges; every array is sized by the boundary (edges,
pinch corners, output vertices), none by the pixels.
"""

import numpy as np

cdef extern from *:
    """
    /* Directions E, N, W, S in the map's coordinates (x right, y = row index). */
    static const int CDT_DX[4] = {1, 0, -1, 0};
    static const int CDT_DY[4] = {0, 1, 0, -1};
    """
    const int DX "CDT_DX"[4]
    const int DY "CDT_DY"[4]


cdef inline bint _is_free(
    const unsigned char* pad, long stride, long x, long y, int sx, int sy
) noexcept nogil:
    """Whether the pixel touching corner (x, y) on the (sx, sy) side is free (pad has a border)."""
    cdef long col = x if sx > 0 else x - 1
    cdef long row = y if sy > 0 else y - 1
    return pad[(row + 1) * stride + col + 1] != 0


cdef inline long long _lower_bound(
    const int* cols, long long lo, long long hi, long c
) noexcept nogil:
    """First index in cols[lo:hi] (sorted) whose value is at least c."""
    cdef long long mid
    while lo < hi:
        mid = (lo + hi) // 2
        if cols[mid] < c:
            lo = mid + 1
        else:
            hi = mid
    return lo


cdef inline long long _emit(
    const int* stack,
    long long lo,
    long long hi,
    int* out,
    long long n_out,
    long long* offsets,
    long long n_loops,
    int* loop_label,
    long long* loop_area2,
    int lab,
) noexcept nogil:
    """Append stack[lo:hi] (x, y pairs) as a closed loop (the caller counts the loop); return
    the new number of output points."""
    cdef long long area2 = 0, i, j
    for i in range(lo, hi):
        j = i + 1 if i + 1 < hi else lo
        area2 += <long long>stack[2 * i] * stack[2 * j + 1] - <long long>stack[2 * j] * stack[2 * i + 1]
        out[2 * n_out] = stack[2 * i]
        out[2 * n_out + 1] = stack[2 * i + 1]
        n_out += 1
    out[2 * n_out] = stack[2 * lo]
    out[2 * n_out + 1] = stack[2 * lo + 1]
    n_out += 1
    loop_label[n_loops] = lab
    loop_area2[n_loops] = area2
    offsets[n_loops + 1] = n_out
    return n_out


def trace(const unsigned char[:, ::1] pad):
    """Trace every boundary of the free pixels along pixel corners, free space on the left.

    ``pad`` is the free mask (1 = free, 0 = blocked; no other values) with a one-pixel
    blocked border. At a corner where two free pixels touch diagonally the walk turns toward
    the free pixel it is following, so free pixels never connect through a corner. A walk that
    comes back to such a corner is cut there into two simple loops, which is how a valid polygon holds a pinch (a
    hole touching the shell or another hole at one point). Only corners where the direction
    changes are kept.

    Rows are scanned top down, so a walk first met on an edge with free space below starts a
    new component (its outer boundary), and one met with free space above is a hole of the
    component whose boundary was last crossed going down that column. Returns closed loops:
    coordinates (int32), CSR offsets, the component each loop bounds and twice its signed
    area, and the number of components.
    """
    cdef long h = pad.shape[0] - 2, w = pad.shape[1] - 2, stride = pad.shape[1]
    cdef const unsigned char* px = &pad[0, 0]
    cdef const unsigned char* r0
    cdef const unsigned char* r1
    cdef long x, y, c, y0, x0
    cdef long long k, q, n, n_p
    cdef bint e_prev, e_cur
    cdef int n_row, p_row
    # Horizontal boundary edges (between vertically adjacent pixels) and pinch corners (two
    # free pixels touching diagonally, see _is_pinch) per corner row, counted, then listed (CSR).
    ptr_a = np.zeros(h + 2, dtype=np.int64)
    pptr_a = np.zeros(h + 2, dtype=np.int64)
    cdef long long[::1] ptr = ptr_a, pptr = pptr_a
    with nogil:
        for y in range(h + 1):
            r0, r1 = px + y * stride, px + (y + 1) * stride
            n_row = 0
            p_row = 0
            # pad holds 0 and 1 only, so xor is "differs"; these loops vectorize.
            for c in range(1, w + 1):
                n_row += r0[c] ^ r1[c]
            for c in range(1, w + 1):  # corner (c - 1, y), between pad columns c - 1 and c
                p_row += (r0[c - 1] ^ r1[c - 1]) & (r0[c] ^ r1[c]) & (r0[c - 1] ^ r0[c])
            ptr[y + 1] = ptr[y] + n_row
            pptr[y + 1] = pptr[y] + p_row
    cdef long long n_h = ptr[h + 1]
    n_p = pptr[h + 1]
    cols_a = np.empty(n_h, dtype=np.int32)
    pcols_a = np.empty(n_p, dtype=np.int32)
    pseen_a = np.full(n_p, -1, dtype=np.int64)  # the walk that last passed each pinch corner
    cdef int[::1] cols_v = cols_a, pcols_v = pcols_a
    cdef long long[::1] pseen_v = pseen_a
    cdef int* cols = &cols_v[0] if n_h else NULL
    cdef int* pcols = &pcols_v[0] if n_p else NULL
    cdef long long* pseen = &pseen_v[0] if n_p else NULL
    with nogil:
        for y in range(h + 1):
            r0, r1 = px + y * stride, px + (y + 1) * stride
            k, q = ptr[y], pptr[y]
            e_prev = False  # the border column has no edge
            c = 1
            while k < ptr[y + 1]:  # stop at the row's last edge
                e_cur = r0[c] != r1[c]
                if e_cur:
                    cols[k] = c - 1
                    k += 1
                    if e_prev and r0[c - 1] != r0[c]:
                        pcols[q] = c - 1
                        q += 1
                e_prev = e_cur
                c += 1

    # A loop turns at most twice per horizontal edge and has two of them.
    out_a = np.empty((2 * n_h + n_h // 2 + 1, 2), dtype=np.int32)
    offsets_a = np.empty(n_h // 2 + 2, dtype=np.int64)
    label_a = np.empty(n_h // 2 + 1, dtype=np.int32)
    area2_a = np.empty(n_h // 2 + 1, dtype=np.int64)
    stack_a = np.empty((2 * n_h + 1, 2), dtype=np.int32)
    owner_a = np.full(max(n_h, 1), -1, dtype=np.int32)  # component of each traced edge
    column_a = np.full(max(w, 1), -1, dtype=np.int32)
    cdef int[:, ::1] out_v = out_a, stack_v = stack_a
    cdef long long[::1] offsets_v = offsets_a, area2_v = area2_a
    cdef int[::1] label_v = label_a, owner_v = owner_a, column_v = column_a
    cdef int* out = &out_v[0, 0]
    cdef int* stack = &stack_v[0, 0]
    cdef long long* offsets = &offsets_v[0]
    cdef long long* loop_area2 = &area2_v[0]
    cdef int* loop_label = &label_v[0]
    cdef int* owner = &owner_v[0]
    cdef int* column_comp = &column_v[0]
    cdef long long n_out = 0, n_loops = 0, serial = 0, top, cut, prev, slot
    cdef int n_comp = 0, lab, d, d0, nd, lft
    cdef bint below, fl, pinch
    offsets[0] = 0
    with nogil:
        for y0 in range(h + 1):
            for k in range(ptr[y0], ptr[y0 + 1]):
                c = cols[k]
                below = px[(y0 + 1) * stride + c + 1] != 0
                if owner[k] >= 0:
                    if below:
                        column_comp[c] = owner[k]
                    continue
                serial += 1
                if below:  # free pixel at larger y: walk +x with it on the left
                    x0, d0, lab = c, 0, n_comp
                    n_comp += 1
                    column_comp[c] = lab
                else:
                    x0, d0, lab = c + 1, 2, column_comp[c]
                owner[k] = lab
                x, y, d = x0, y0, d0
                top = 0
                while True:
                    x += DX[d]
                    y += DY[d]
                    lft = (d + 1) % 4
                    fl = _is_free(px, stride, x, y, DX[d] + DX[lft], DY[d] + DY[lft])
                    if not fl:
                        nd = lft
                    elif _is_free(px, stride, x, y, DX[d] - DX[lft], DY[d] - DY[lft]):
                        nd = (d + 3) % 4
                    else:
                        nd = d
                    if nd != d:
                        pinch = (not fl) and _is_free(
                            px, stride, x, y, DX[d] - DX[lft], DY[d] - DY[lft]
                        )
                        cut = -1
                        if pinch:
                            slot = _lower_bound(pcols, pptr[y], pptr[y + 1], x)
                            prev = pseen[slot]
                            if prev >= 0 and (prev >> 32) == serial:
                                cut = prev & <long long>0xFFFFFFFF
                            else:
                                pseen[slot] = (serial << 32) | top
                        if cut >= 0:
                            n_out = _emit(
                                stack, cut, top, out, n_out, offsets, n_loops,
                                loop_label, loop_area2, lab,
                            )
                            n_loops += 1
                            top = cut + 1
                        else:
                            stack[2 * top] = x
                            stack[2 * top + 1] = y
                            top += 1
                    d = nd
                    if x == x0 and y == y0 and d == d0:
                        break
                    if d == 0:
                        owner[_lower_bound(cols, ptr[y], ptr[y + 1], x)] = lab
                    elif d == 2:
                        owner[_lower_bound(cols, ptr[y], ptr[y + 1], x - 1)] = lab
                n_out = _emit(
                    stack, 0, top, out, n_out, offsets, n_loops, loop_label, loop_area2, lab
                )
                n_loops += 1
    return (
        out_a[:n_out],
        offsets_a[: n_loops + 1],
        label_a[:n_loops],
        area2_a[:n_loops],
        n_comp,
    )


def blocked_runs(const unsigned char[:, ::1] blocked) -> int:
    """The number of horizontal runs of blocked (non-zero) pixels, row by row: one pass, no
    temporary arrays (see ``build.vertex_floor_bound``)."""
    cdef Py_ssize_t h = blocked.shape[0], w = blocked.shape[1], r, c
    cdef long long runs = 0
    with nogil:
        for r in range(h):
            if w:
                runs += blocked[r, 0] != 0
            for c in range(1, w):
                runs += (blocked[r, c] != 0) & (blocked[r, c - 1] == 0)
    return runs
