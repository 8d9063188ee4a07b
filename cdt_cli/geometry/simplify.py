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
from cdt_cli.geometry._simplify import (
    assemble,
    bucket_edges,
    duplicates,
    interior_points,
    keep_ring,
    keep_rings,
    ring_areas2,
)
from cdt_cli.geometry.tolerances import MIN_BUCKET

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
    size = max(math.sqrt(max(w * h, w * w / n, h * h / n, MIN_BUCKET) / n), MIN_BUCKET)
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


def _failures(inp: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Mask of results that are invalid, not covered by their input, or touch themselves anew
    (for inexact chord tests: coordinates that are not all small integers)."""
    bad = ~shapely.is_valid(out)
    bad |= ~shapely.covers(inp, out)
    holed = np.flatnonzero(~bad & (shapely.get_num_interior_rings(out) > 0))
    touching = holed[~shapely.is_simple(shapely.boundary(out[holed]))]
    for i in touching:
        bad[i] = _new_contacts(inp[i], out[i])
    return bad


def _unsound(
    out: np.ndarray, coords: np.ndarray, r_off: np.ndarray, p_off: np.ndarray, area_in: np.ndarray
) -> np.ndarray:
    """Mask of results that are not valid polygons, when the chord tests were exact.

    Then no chord meets the input boundary outside its own notch, so chords neither cross nor
    touch anything new, and only two failures remain: a ring thinner than the tolerance that
    collapses or turns inside out (its signed area loses its sign), and a hole swallowed
    whole by a notch of its shell or of another hole (a point strictly inside the hole lies
    outside the new shell, or inside another new hole). Both are tested in near-linear time
    (GEOS's full validity test is quadratic-ish in the number of holes); a polygon whose test
    rounding could decide is checked by GEOS instead. ``area_in`` is twice the signed area of
    each input ring.
    """
    n_rings = len(r_off) - 1
    owner = np.repeat(np.arange(len(out)), np.diff(p_off))
    area, err = ring_areas2(coords, r_off)
    bad = np.zeros(len(out), dtype=bool)
    bad[owner[(np.abs(area) <= err) | ((area > 0) != (area_in > 0))]] = True
    is_hole = np.ones(n_rings, dtype=bool)
    is_hole[p_off[:-1]] = False
    holes = np.flatnonzero(is_hole & ~bad[owner])
    if len(holes) == 0:
        return bad
    px, py, unsure = interior_points(coords, r_off, holes)
    one_ring = shapely.from_ragged_array(
        shapely.GeometryType.POLYGON, coords, (r_off, np.arange(n_rings + 1))
    )
    shells = one_ring[p_off[:-1]]
    shapely.prepare(shells)
    hole_owner = owner[holes]
    outside = ~shapely.contains_xy(shells[hole_owner], px, py)
    bad[hole_owner[outside]] = True
    point, ring = shapely.STRtree(one_ring[holes]).query(shapely.points(px, py), predicate="within")
    other = (point != ring) & (hole_owner[point] == hole_owner[ring])
    bad[hole_owner[point[other]]] = True
    check = np.unique(hole_owner[unsure.view(bool)])
    check = check[~bad[check]]
    bad[check] = ~shapely.is_valid(out[check])
    return bad


def _ranges(starts: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Concatenated aranges: starts[i] .. starts[i] + sizes[i] - 1 for every i."""
    ends = np.cumsum(sizes)
    return np.repeat(starts - ends + sizes, sizes) + np.arange(ends[-1] if len(ends) else 0)


def _polygons_of(
    closed: np.ndarray, ring_off: np.ndarray, poly_off: np.ndarray, which: np.ndarray
) -> np.ndarray:
    """Shapely polygons ``which`` of ragged arrays (closed ring coordinates, offsets)."""
    n_rings = poly_off[which + 1] - poly_off[which]
    rings = _ranges(poly_off[which], n_rings)
    sizes = ring_off[rings + 1] - ring_off[rings]
    coords = closed[_ranges(ring_off[rings], sizes)]
    r_off = np.concatenate(([0], np.cumsum(sizes)))
    p_off = np.concatenate(([0], np.cumsum(n_rings)))
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, coords, (r_off, p_off))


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
    return list(simplify_ragged(closed, ring_off, poly_off, tol, polys))


def simplify_ragged(
    closed: np.ndarray,
    ring_off: np.ndarray,
    poly_off: np.ndarray,
    tol: float,
    polys: np.ndarray | None = None,
) -> np.ndarray:
    """``simplify_polygons`` of polygons given as shapely's ragged arrays: closed ring
    coordinates (n, 2), ring offsets into them and polygon offsets into the rings.

    The tracer hands its output over this way, so no input geometry is built except for a
    polygon that keeps its input (or for every one with inexact chord tests), unless the
    input ``polys`` are at hand. Returns an array of polygons.
    """
    tol = _check_tol(tol)
    if not np.all(np.isfinite(closed)):
        raise CdtError("polygon has non-finite coordinates")
    closed = np.ascontiguousarray(closed, dtype=np.float64)
    ring_off = np.asarray(ring_off, dtype=np.int64)
    poly_off = np.asarray(poly_off, dtype=np.int64)
    n_polys = len(poly_off) - 1
    area_in = ring_areas2(closed, ring_off)[0]
    n_rings = len(ring_off) - 1
    is_open = np.ones(len(closed), dtype=bool)
    is_open[ring_off[1:] - 1] = False
    x, y = np.ascontiguousarray(closed[is_open, 0]), np.ascontiguousarray(closed[is_open, 1])
    del is_open
    open_off = ring_off - np.arange(n_rings + 1)
    ring_owner = np.repeat(np.arange(n_polys), np.diff(poly_off))
    is_shell = np.zeros(n_rings, dtype=bool)
    is_shell[poly_off[:-1]] = True
    poly_of = np.repeat(ring_owner, np.diff(open_off))
    forced = duplicates(_bits(x), _bits(y), poly_of)
    grid = _edge_grid(x, y, open_off, poly_of)
    del poly_of
    exact = _exact(x, y)
    if polys is None and not exact:
        polys = _polygons_of(closed, ring_off, poly_off, np.arange(n_polys))

    result = np.empty(n_polys, dtype=object)
    keep = np.ones(len(x), dtype=bool)
    pending = np.arange(n_polys)
    for level in range(MAX_HALVINGS + 1 if tol > 0 else 1):
        if len(pending) == 0:
            break
        active = np.isin(ring_owner, pending)
        tols = np.full(n_rings, tol / 2**level)
        keep_rings(
            x,
            y,
            open_off,
            is_shell.view(np.uint8),
            tols,
            active.view(np.uint8),
            forced,
            keep.view(np.uint8),
            grid,
        )
        rings = np.flatnonzero(active)
        coords, r_off = assemble(x, y, open_off, keep.view(np.uint8), rings)
        p_off = np.searchsorted(rings, poly_off[np.append(pending, pending[-1] + 1)])
        out = shapely.from_ragged_array(shapely.GeometryType.POLYGON, coords, (r_off, p_off))
        if exact:
            bad = _unsound(out, coords, r_off, p_off, area_in[rings])
        else:
            bad = _failures(polys[pending], out)
        result[pending[~bad]] = out[~bad]
        pending = pending[bad]
    if len(pending) and polys is None:
        result[pending] = _polygons_of(closed, ring_off, poly_off, pending)
    elif len(pending):
        result[pending] = polys[pending]
    return result
