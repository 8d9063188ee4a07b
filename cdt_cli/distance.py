"""Exact distance fields: GetGoal's closed form at every pixel centre of a grid, vectorised.

For a goal x in cell C, GetGoal's value is the minimum over C's candidates (r, J) of
g(r) + min over p in J of |r - p| + |p - x|. Over a whole cell that splits into two kinds of
terms, each the length of a real path, whose minimum is exactly GetGoal's value:

- *point sources* (p, w) with value w + |x - p|: the reflex corners of C and the start (J is a
  point), and both ends of every envelope piece with w = g(r) + |r - end| (the clamped case);
- *cones* (r, g, J) with value g + |x - r| where the ray r -> x crosses J (the unclamped case:
  C lies across J from r, so the best point of J is the crossing, else the nearer end, since
  |r - p| + |p - x| is convex along J).

Point sources at the same place, or reached more cheaply through another source of the same
cell, are dropped first. Cells are rasterised with numpy scanlines (the x-extent of a convex
cell on every pixel row); a cell's point sources are broadcast over its pixels in blocks of
bounded size, and each cone is evaluated only on its own scanline runs (the cone meets a cell
in a small part of it). Memory stays bounded and there is no Python work per pixel.

Only numpy here (no geometry libraries), like the query path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import CdtError
from .getgoal import AX, AY, BX, BY, RX, RY, G
from .predicates import orient_signs

# Elements per broadcast block (terms x rows x columns): a few MB of float64 per array.
BLOCK = 1 << 18
# Pixels of one cell handled at once (a huge open room is done in bands of rows).
CHUNK = 1 << 20
# Pixel centres this close to a cell (in pixels, relative to the grid size) are candidates,
# then decided exactly (``_exact_runs``).
REL_EPS = 1e-9


@dataclass(frozen=True)
class Grid:
    """Pixel centres ``origin + (c + 0.5, r + 0.5) * step`` in the map's local frame (a
    raster's pixel frame)."""

    origin: tuple[float, float]
    step: float  # source pixels per grid pixel
    shape: tuple[int, int]  # (rows, cols)


def map_grid(m, *, shape: tuple[int, int] | None = None, scale: float = 1.0) -> Grid:
    """The map's raster grid (``shape`` rows x cols, else the one it was built from), ``scale``
    times finer; a map without a raster (GeoJSON) uses one cell per unit over its bounds."""
    if not (np.isfinite(scale) and scale > 0):
        raise CdtError(f"scale must be a positive number, got {scale}")
    raster = shape if shape is not None else m.meta.get("raster_shape")
    if raster:
        h, w = (int(v) for v in raster)
        if h <= 0 or w <= 0:
            raise CdtError(f"grid shape must be positive, got {h} x {w}")
        origin = (0.0, 0.0)
        step = 1.0 / scale
    else:  # one grid cell per map unit, on whole map units
        b = np.asarray(m.user_bounds, np.float64)
        lo, hi = np.floor(b[:2]), np.ceil(b[2:])
        origin = tuple(float(v) for v in m.to_local(lo))
        w, h = (max(1, int(v)) for v in hi - lo)
        step = 1.0 / scale / m.unit
    rows, cols = max(1, round(h * scale)), max(1, round(w * scale))
    if rows * cols > 2**31:
        raise CdtError(f"a {rows} x {cols} field is too large (lower --scale)")
    return Grid(origin, step, (rows, cols))


def distance_field(
    init, *, shape: tuple[int, int] | None = None, scale: float = 1.0, dtype=np.float32
) -> np.ndarray:
    """Geodesic distance from the start at every pixel centre of the map's raster grid.

    ``shape`` (rows, cols) overrides the raster the map was built from; ``scale`` makes the grid
    that many times finer (or coarser, below 1). float32, inf in obstacles and in components the
    start cannot reach; each value equals ``init.get_goal(centre).length`` (computed in float64;
    ``dtype=np.float64`` keeps every digit).
    """
    return distance_on_grid(init, map_grid(init.map, shape=shape, scale=scale), dtype=dtype)


def field_georef(m, grid: Grid) -> dict:
    """Where a grid's pixels lie in the map's frame (for sidecars and GeoTIFF tags).

    ``origin``: the map-frame point of pixel [0, 0]'s outer corner; ``step``: signed map units
    per column (x) and per row (y; negative in a world frame, whose y points up).
    """
    o = np.asarray(grid.origin, np.float64)
    corner, right, down = m.to_user(np.array([o, o + (grid.step, 0.0), o + (0.0, grid.step)]))
    return {
        "origin": corner.tolist(),
        "step": [float(right[0] - corner[0]), float(down[1] - corner[1])],
        "shape": list(grid.shape),
        "frame": m.frame.to_dict(),
    }


def grid_centres(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Local-frame x of every grid column and y of every grid row."""
    rows, cols = grid.shape
    u = grid.origin[0] + (np.arange(cols) + 0.5) * grid.step
    v = grid.origin[1] + (np.arange(rows) + 0.5) * grid.step
    return u, v


def distance_on_grid(init, grid: Grid, *, dtype=np.float32) -> np.ndarray:
    """``distance_field`` on any grid of the map's local frame (e.g. a picture's pixels), in
    the map's units."""
    m = init.map
    t = m.topology
    rows, cols = grid.shape
    # values are computed in float64; rounding is monotone, so storing them rounded and
    # taking minima there gives the rounded minimum
    out = np.full(rows * cols, np.inf, dtype)
    xs, ys = grid_centres(grid)
    pts, (c_ptr, cones) = _cell_terms(init.candidates, t.n_cells)
    scale, shift = _grid_affine(grid)
    cone_grid = _grid_cones(cones, scale, shift)
    cx, cy, cg = (np.ascontiguousarray(cones[:, k]) for k in range(3))
    edges = m.locator.edge_xy
    for cell, r0, lo, hi in _cell_rows(t, t.corners * scale + shift, grid.shape):
        p0, p1 = pts[0][cell], pts[0][cell + 1]
        k0, k1 = c_ptr[cell], c_ptr[cell + 1]
        if p0 == p1 and k0 == k1:
            continue  # a cell the start does not reach
        cell_edges = edges[t.cell_ptr[cell] : t.cell_ptr[cell + 1]]
        lo, hi = _exact_runs(cell_edges, xs, ys, r0, lo, hi)
        n = np.maximum(hi - lo + 1, 0)
        first = np.cumsum(n) - n  # index of each row's first pixel among the cell's pixels
        row = np.repeat(np.arange(r0, r0 + len(lo)), n)
        col = np.repeat(lo - first, n) + np.arange(n.sum())
        best = _source_min(xs[col], ys[row], pts[1][p0:p1])
        for k, dr, c_lo, c_n in _cone_spans(cone_grid[k0:k1], r0, lo, hi):
            c = np.repeat(c_lo - np.cumsum(c_n) + c_n, c_n) + np.arange(c_n.sum())
            r = np.repeat(dr, c_n)
            kk = np.repeat(k + k0, c_n)
            val = _dist(xs[c] - cx[kk], ys[r0 + r] - cy[kk])
            val += cg[kk]
            np.minimum.at(best, first[r] + c - lo[r], val)
        flat = row * cols + col
        out[flat] = np.minimum(out[flat], (best * m.unit).astype(dtype))
    return out.reshape(rows, cols)


def _grid_affine(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """(scale, shift) with grid = local * scale + shift: pixel centre (r, c) sits at (c, r)."""
    scale = np.full(2, 1.0 / grid.step)
    shift = -np.asarray(grid.origin) / grid.step - 0.5
    return scale, shift


def _grid_cones(cones: np.ndarray, scale: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Cone apexes and edge directions (rx, ry, ux, uy, vx, vy) in grid coordinates, u to v
    counter-clockwise there too (a frame with y up mirrors them)."""
    u, v = cones[:, 3:5] * scale, cones[:, 5:7] * scale
    if scale[0] * scale[1] < 0:
        u, v = v, u
    return np.column_stack([cones[:, :2] * scale + shift, u, v])


def _cone_spans(cg: np.ndarray, r0: int, lo: np.ndarray, hi: np.ndarray):
    """(cone, row offset, first column, column count) of a cell's pixel runs inside each cone,
    in groups of at most about BLOCK pixels."""
    rx, ry, ux, uy, vx, vy = (cg[:, k, None] for k in range(6))
    dy = (r0 + np.arange(len(lo)))[None, :] - ry
    with np.errstate(divide="ignore", invalid="ignore"):
        b1 = rx + ux * dy / uy  # cross(u, x - r) >= 0: x <= b1 if uy > 0, x >= b1 if uy < 0
        b2 = rx + vx * dy / vy  # cross(x - r, v) >= 0: x >= b2 if vy > 0, x <= b2 if vy < 0
    left = np.maximum(np.where(uy < 0, b1, -np.inf), np.where(vy > 0, b2, -np.inf))
    right = np.minimum(np.where(uy > 0, b1, np.inf), np.where(vy < 0, b2, np.inf))
    c_lo = np.maximum(np.ceil(left.clip(-1.0, 1e18)), lo).astype(np.int64)
    c_hi = np.minimum(np.floor(right.clip(-1.0, 1e18)), hi).astype(np.int64)
    n = np.maximum(c_hi - c_lo + 1, 0)
    n[((uy == 0) & (ux * dy < 0)) | ((vy == 0) & (vx * dy > 0))] = 0
    group = np.cumsum(n.sum(axis=1)) // BLOCK
    for gk in np.unique(group).tolist():
        k, dr = np.nonzero((group == gk)[:, None] & (n > 0))
        if len(k):
            yield k, dr, c_lo[k, dr], n[k, dr]


def _cell_rows(t, corners: np.ndarray, shape: tuple[int, int]):
    """(cell, first row, first and last column of every row) of the pixel centres each cell
    holds (closed, within a hair), by intersecting each row with the cell's edges; a cell
    with many pixels comes in several bands of rows."""
    rows, cols = shape
    eps = REL_EPS * max(rows, cols, 1)
    counts = np.diff(t.cell_ptr)
    cell_of = np.repeat(np.arange(t.n_cells), counts)
    nxt = np.arange(len(t.cell_corners)) + 1
    nxt[t.cell_ptr[1:] - 1] = t.cell_ptr[:-1]
    p, q = corners[t.cell_corners], corners[t.cell_corners[nxt]]
    ylo, yhi = np.minimum(p[:, 1], q[:, 1]), np.maximum(p[:, 1], q[:, 1])
    r0 = np.maximum(np.ceil(ylo - eps), 0).astype(np.int64)
    r1 = np.minimum(np.floor(yhi + eps), rows - 1).astype(np.int64)
    n = np.where((yhi > ylo) & (r1 >= r0), r1 - r0 + 1, 0)
    edge = np.repeat(np.arange(len(p)), n)
    row = r0[edge] + np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    pe, qe = p[edge], q[edge]
    s = np.clip((row - pe[:, 1]) / (qe[:, 1] - pe[:, 1]), 0.0, 1.0)
    x = pe[:, 0] + s * (qe[:, 0] - pe[:, 0])
    key = cell_of[edge] * rows + row
    order = np.argsort(key, kind="stable")
    key, x = key[order], x[order]
    if not len(key):
        return
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    lo = np.maximum(np.ceil(np.minimum.reduceat(x, first) - eps), 0).astype(np.int64)
    hi = np.minimum(np.floor(np.maximum.reduceat(x, first) + eps), cols - 1).astype(np.int64)
    cell, row = np.divmod(key[first], rows)
    # runs of rows of one cell, cut so that each holds at most about CHUNK pixels
    chunk = np.cumsum(np.maximum(hi - lo + 1, 0)) // CHUNK
    run = np.flatnonzero(np.r_[True, (cell[1:] != cell[:-1]) | (chunk[1:] != chunk[:-1]), True])
    for a, b in zip(run[:-1].tolist(), run[1:].tolist(), strict=True):
        lo_c, hi_c = lo[a:b], hi[a:b]
        if (hi_c >= lo_c).any():
            yield int(cell[a]), int(row[a]), lo_c, hi_c


def _exact_runs(edges: np.ndarray, xs, ys, r0: int, lo: np.ndarray, hi: np.ndarray):
    """The runs of ``_cell_rows`` (found within a hair) cut to the pixel centres the cell
    holds exactly (the point location's predicate): a centre a hair outside is left to the
    cells that hold it. Only the ends of each run, and the whole first and last rows, can lie
    outside a convex cell, so only they are tested."""
    lo, hi = lo.copy(), hi.copy()
    live = np.flatnonzero(hi >= lo)
    if not len(live):
        return lo, hi
    first, last = int(live[0]), int(live[-1])
    mid = live[(live != first) & (live != last)]
    whole = [np.arange(lo[r], hi[r] + 1) for r in sorted({first, last})]
    rows = np.concatenate(
        [mid, mid, *[np.full(len(w), r) for r, w in zip(sorted({first, last}), whole, strict=True)]]
    )
    cols = np.concatenate([lo[mid], hi[mid], *whole])
    e = edges[None]
    px, py = xs[cols][:, None], ys[r0 + rows][:, None]
    inside = (orient_signs(e[..., 0], e[..., 1], e[..., 2], e[..., 3], px, py) >= 0).all(axis=1)
    m = len(mid)
    lo[mid[~inside[:m]]] += 1
    hi[mid[~inside[m : 2 * m]]] -= 1
    for r in {first, last}:  # a whole first or last row may be outside: keep its held columns
        held = cols[2 * m :][(rows[2 * m :] == r) & inside[2 * m :]]
        lo[r], hi[r] = (held.min(), held.max()) if len(held) else (1, 0)
    return lo, hi


def _cell_terms(cand, n_cells: int):
    """Per cell CSR of point sources (x, y, w) and cones (rx, ry, g, ux, uy, vx, vy)."""
    tab = cand.table
    cell = np.repeat(np.arange(n_cells), np.diff(cand.ptr))
    r, a, b, g = tab[:, [RX, RY]], tab[:, [AX, AY]], tab[:, [BX, BY]], tab[:, G]
    piece = (a != b).any(axis=1) | (a != r).any(axis=1)
    src_cell = np.concatenate([cell[~piece], cell[piece], cell[piece]])
    src = np.vstack(
        [
            np.column_stack([r[~piece], g[~piece]]),
            np.column_stack([a[piece], g[piece] + np.hypot(*(a - r)[piece].T)]),
            np.column_stack([b[piece], g[piece] + np.hypot(*(b - r)[piece].T)]),
        ]
    )
    src_cell, src = _prune_sources(src_cell, src)
    u, v = (a - r)[piece], (b - r)[piece]
    flip = (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) < 0
    u[flip], v[flip] = v[flip], u[flip].copy()
    cone = np.column_stack([r[piece], g[piece], u, v])
    return _csr(src_cell, src, n_cells), _csr(cell[piece], cone, n_cells)


def _prune_sources(cell: np.ndarray, src: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop a point source when another of its cell reaches it strictly more cheaply
    (w_j + |p_j - p_i| < w_i: then it is below it everywhere) or sits at the same place."""
    order = np.lexsort((src[:, 2], src[:, 1], src[:, 0], cell))
    cell, src = cell[order], src[order]
    same = np.r_[False, (cell[1:] == cell[:-1]) & (src[1:, :2] == src[:-1, :2]).all(axis=1)]
    cell, src = cell[~same], src[~same]
    ptr = np.searchsorted(cell, np.arange(cell.max() + 2)) if len(cell) else np.zeros(1, int)
    cnt = np.diff(ptr)[cell]
    i = np.repeat(np.arange(len(cell)), cnt)
    j = np.repeat(ptr[cell], cnt) + np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    d = np.hypot(src[i, 0] - src[j, 0], src[i, 1] - src[j, 1])
    beaten = np.zeros(len(cell), bool)
    beaten[i[src[j, 2] + d < src[i, 2]]] = True
    return cell[~beaten], src[~beaten]


def _csr(cell: np.ndarray, rows: np.ndarray, n_cells: int) -> tuple[list[int], np.ndarray]:
    order = np.argsort(cell, kind="stable")
    ptr = np.searchsorted(cell[order], np.arange(n_cells + 1))
    return ptr.tolist(), np.ascontiguousarray(rows[order])


def _source_min(x: np.ndarray, y: np.ndarray, src: np.ndarray) -> np.ndarray:
    """min over point sources (px, py, w) of w + |(x, y) - p| at every point, blocked."""
    best = np.full(len(x), np.inf)
    for t0 in range(0, len(src), 64):
        part = src[t0 : t0 + 64]
        step = max(1, BLOCK // len(part))
        for i0 in range(0, len(x), step):
            sl = slice(i0, i0 + step)
            v = _dist(x[None, sl] - part[:, :1], y[None, sl] - part[:, 1:2])
            v += part[:, 2:3]
            np.minimum(best[sl], v.min(axis=0), out=best[sl])
    return best


def _dist(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """sqrt(dx^2 + dy^2) in place of dx (three times faster than np.hypot; map coordinates
    are far from overflow)."""
    np.multiply(dx, dx, out=dx)
    dx += np.square(dy, out=dy)
    return np.sqrt(dx, out=dx)
