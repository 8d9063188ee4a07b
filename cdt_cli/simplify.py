"""Conservative one-sided simplification of free-space boundaries.

Boundaries traced from occupancy rasters are pixel staircases. Eroding them before a plain
Douglas-Peucker closes narrow corridors and leaves most staircases in place, so this module
simplifies without eroding: a run of vertices is replaced by its chord only when the whole run
lies on the obstacle side of (or on) the chord and within ``tol`` of it. The result only ever
gives free space up, in notches at most ``tol`` deep, and the chords of a digital straight line
run along the obstacle's outer corners, so a long staircase of any slope collapses to a few
vertices once ``tol`` exceeds its thickness (below sqrt(2) pixels for every slope).

The output vertices are a subsequence of the input vertices; vertices that occur twice in a
polygon (pinch points where rings touch) are always kept. ``simplify_polygons`` checks every
result (valid, covered by its input, no new ring contacts) and retries a failing polygon with a
halved tolerance, down to the input itself.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from cdt_cli.errors import CdtError, finite_nonnegative
from cdt_cli.kernels.simplify import (
    assemble,
    bucket_edges,
    duplicates,
    keep_ring,
    keep_rings,
)

#: Halvings of the tolerance tried for a polygon whose result fails a check before keeping it.
MAX_HALVINGS = 4


def _edge_grid(x: np.ndarray, y: np.ndarray, ring_off: np.ndarray, poly_of: np.ndarray) -> tuple:
    """Uniform grid over all boundary edges, about two edges per cell, for the chord tests."""
    n = len(x)
    ring_len = np.diff(ring_off)
    ring_start = np.repeat(ring_off[:-1], ring_len)
    nxt = np.arange(1, n + 1)
    nxt[ring_off[1:] - 1] = ring_off[:-1]
    x0, y0 = float(x.min()), float(y.min())
    w, h = float(x.max()) - x0, float(y.max()) - y0
    size = max(math.sqrt(max(w * h, w * w / n, h * h / n, 1e-300) / n), 1e-300)
    ncx, ncy = int(w / size) + 1, int(h / size) + 1
    start, edges = bucket_edges(x, y, nxt, x0, y0, size, ncx, ncy)
    return (
        x,
        y,
        nxt,
        ring_start,
        poly_of,
        start,
        edges,
        np.array([x0, y0, size]),
        np.array([ncx, ncy], dtype=np.int64),
    )


def _exact(x: np.ndarray, y: np.ndarray) -> bool:
    """Whether the chord tests are exact: integral coordinates below 2**25 (orientations are
    exact for any input, the free-side and distance tests only for these)."""
    return all(np.all(v == np.round(v)) and np.abs(v).max() < 2**25 for v in (x, y))


def _check_tol(tol: float) -> float:
    return finite_nonnegative(tol, "simplification tolerance")


def _bits(v: np.ndarray) -> np.ndarray:
    """Coordinate bit patterns, with -0.0 folded onto 0.0 so equal values hash equally."""
    return np.ascontiguousarray(v + 0.0).view(np.int64)


def simplify_ring(ring: np.ndarray, tol: float, free_left: bool = True) -> np.ndarray:
    """Conservative simplification of one closed ring (n, 2), given without its closing point.

    Free space lies left of the walk when ``free_left``. Returns a subsequence of the vertices
    in which every dropped run lies on the obstacle side of, or on, its chord and within
    ``tol`` of it; vertices occurring twice are kept, and at least 3 vertices remain.
    """
    tol = _check_tol(tol)
    pts = np.asarray(ring, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise CdtError(f"ring must be an (n, 2) array of points, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise CdtError("ring has non-finite coordinates")
    x, y = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    n = len(x)
    if n == 0:
        return pts.copy()
    group = np.zeros(n, dtype=np.int64)
    forced = duplicates(_bits(x), _bits(y), group)
    keep = np.ones(n, dtype=bool)
    grid = _edge_grid(x, y, np.array([0, n]), group)
    keep_ring(x, y, 1.0 if free_left else -1.0, tol, forced, keep.view(np.uint8), grid)
    return pts[keep]


def _new_contacts(inp: shapely.Polygon, out: shapely.Polygon) -> bool:
    """True if two rings of ``out`` meet anywhere their counterparts in ``inp`` do not."""
    rings_in, rings_out = shapely.get_rings(inp), shapely.get_rings(out)
    left, right = shapely.STRtree(rings_out).query(rings_out, predicate="intersects")
    pair = left < right
    left, right = left[pair], right[pair]
    meet_in = shapely.intersection(rings_in[left], rings_in[right])
    meet_out = shapely.intersection(rings_out[left], rings_out[right])
    return not bool(np.all(shapely.equals(meet_in, meet_out)))


def _failures(inp: np.ndarray, out: np.ndarray, exact: bool) -> np.ndarray:
    """Mask of results that are invalid, not covered by their input, or touch themselves anew.

    With exact chord tests no chord meets the input boundary outside its own notch, so
    chords neither cross nor touch anything new, and a valid result is covered by its input:
    only validity is tested (it catches a hole swallowed whole by a notch).
    """
    bad = ~shapely.is_valid(out)
    if exact:
        return bad
    bad |= ~shapely.covers(inp, out)
    holed = np.flatnonzero(~bad & (shapely.get_num_interior_rings(out) > 0))
    touching = holed[~shapely.is_simple(shapely.boundary(out[holed]))]
    for i in touching:
        bad[i] = _new_contacts(inp[i], out[i])
    return bad


def simplify_polygons(polygons: list[shapely.Polygon], tol: float) -> list[shapely.Polygon]:
    """Conservatively simplify every ring of every polygon (see the module docstring).

    Each result is a valid polygon covered by its input, with the same holes, whose rings meet
    only where the input's rings meet and whose boundary is within ``tol`` of the input's.
    A polygon whose result fails is retried with the tolerance halved, at most
    ``MAX_HALVINGS`` times, and is otherwise returned unchanged.
    """
    tol = _check_tol(tol)
    polys = np.asarray(list(polygons), dtype=object)
    if len(polys) == 0:
        return []
    if not np.all(shapely.get_type_id(polys) == shapely.GeometryType.POLYGON):
        raise CdtError("simplify_polygons takes polygons only")
    _, closed, (ring_off, poly_off) = shapely.to_ragged_array(polys)
    if not np.all(np.isfinite(closed)):
        raise CdtError("polygon has non-finite coordinates")
    n_rings = len(ring_off) - 1
    is_open = np.ones(len(closed), dtype=bool)
    is_open[ring_off[1:] - 1] = False
    x, y = np.ascontiguousarray(closed[is_open, 0]), np.ascontiguousarray(closed[is_open, 1])
    ring_off = ring_off - np.arange(n_rings + 1)
    ring_owner = np.repeat(np.arange(len(polys)), np.diff(poly_off))
    is_shell = np.zeros(n_rings, dtype=bool)
    is_shell[poly_off[:-1]] = True
    poly_of = np.repeat(ring_owner, np.diff(ring_off))
    forced = duplicates(_bits(x), _bits(y), poly_of)
    grid = _edge_grid(x, y, ring_off, poly_of)
    exact = _exact(x, y)

    result = polys.copy()
    keep = np.ones(len(x), dtype=bool)
    pending = np.arange(len(polys))
    for level in range(MAX_HALVINGS + 1 if tol > 0 else 1):
        if len(pending) == 0:
            break
        active = np.isin(ring_owner, pending)
        tols = np.full(n_rings, tol / 2**level)
        keep_rings(
            x,
            y,
            ring_off,
            is_shell.view(np.uint8),
            tols,
            active.view(np.uint8),
            forced,
            keep.view(np.uint8),
            grid,
        )
        rings = np.flatnonzero(active)
        coords, r_off = assemble(x, y, ring_off, keep.view(np.uint8), rings)
        p_off = np.searchsorted(rings, poly_off[np.append(pending, pending[-1] + 1)])
        out = shapely.from_ragged_array(shapely.GeometryType.POLYGON, coords, (r_off, p_off))
        bad = _failures(polys[pending], out, exact)
        result[pending[~bad]] = out[~bad]
        pending = pending[bad]
    return list(result)
