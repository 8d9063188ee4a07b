"""Occupancy's one pass over the image: channel sum -> lookup table (see ``occupancy``)."""

ctypedef fused pixel:
    unsigned char
    unsigned short


def apply_table(
    const pixel[:, :, ::1] img,
    int n_colour,
    int weight,
    int alpha_mode,
    int maxval,
    const unsigned char[::1] table,
    bint alpha_blocked,
    unsigned char[:, ::1] out,
):
    """Fill ``out`` (h, w) from ``img`` (h, w, channels). alpha_mode 0 none, 1 averaged in,
    2 must be opaque (else ``alpha_blocked``)."""
    cdef Py_ssize_t h = img.shape[0], w = img.shape[1], i, j
    cdef int k
    cdef long s
    with nogil:
        for i in range(h):
            for j in range(w):
                s = 0
                for k in range(n_colour):
                    s += img[i, j, k]
                s *= weight
                if alpha_mode == 1:
                    s += img[i, j, n_colour]
                elif alpha_mode == 2 and img[i, j, n_colour] != maxval:
                    out[i, j] = alpha_blocked
                    continue
                out[i, j] = table[s]
