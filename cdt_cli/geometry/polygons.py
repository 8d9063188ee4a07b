"""Conservative free-space polygons from an occupancy mask or from free-space geometry.

The planner needs free space as polygons whose interior never enters an obstacle. From a mask
the boundary is traced exactly along pixel corners by a compiled tracer (one pass over the
boundary edges, no geometry unions), which yields one polygon per 4-connected component of
free pixels. Inflation and simplification then only ever shrink that exact geometry:

- ``inflate=R`` keeps the free pixels whose square is at least R from every blocked pixel
  square, decided exactly on the raster before tracing (docs/dissection.md), so inflated
  obstacles may touch, merge or pinch in any way: the tracer handles every case.
- ``simplify=EPS`` then replaces runs of boundary vertices by chords that only give free space
  up, in notches at most EPS + 0.5 px deep (``cdt_cli.geometry.simplify``); nothing is eroded.

Free-space geometry (GeoJSON) is simplified the same way, then inflated by a GEOS offset.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import cv2
import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from cdt_cli.errors import CdtError, finite_nonnegative
from cdt_cli.geometry._polygons import trace
from cdt_cli.geometry.simplify import simplify_polygons, simplify_ragged
from cdt_cli.geometry.tolerances import NEGLIGIBLE_RADIUS, RADIUS_REPORT_SLACK

#: Segments per quarter circle of an inflation arc; the radius is scaled by 1/cos(pi/(4*q)).
QUAD_SEGS = 8
# GEOS may space an offset arc's first vertices up to twice the quadrant step apart: scale
# the erosion so that even such a chord stays outside the true robot disc.
INFLATE_FACTOR = 1.0 / math.cos(math.pi / (2 * QUAD_SEGS))
#: Douglas-Peucker tolerance as a fraction of EPS; below 1/2 keeps the result conservative.
# A pixel staircase along a straight edge is up to sqrt(2) px deep from its outer corners, so
# rasters are simplified at EPS + 0.5 px: at the default EPS = 1 every straight obstacle edge
# collapses to a few vertices, and no boundary moves more than EPS + 0.5 px into free space.
STAIRCASE_SLACK = 0.5
#: Raster inflation dilates the blocked pixels while ceil(radius**2) is at most this (radius
#: up to 12 px, a 25 x 25 kernel); beyond, a distance transform is cheaper.
DILATE_MAX_SQUARED = 144
#: GeoJSON offsets are snapped to a grid of 2**-SNAP_BITS of the map's extent.
SNAP_BITS = 30
#: Below this, squared lattice distances are told apart exactly by cv2's float32 distances.
_EXACT_SQUARES = 2**22
#: Masks with more pixels than this report progress stages.
PROGRESS_PIXELS = 4_000_000


def _exact_rings(free: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel-exact polygons, one per 4-connected free component, as shapely's ragged arrays:
    closed ring coordinates (float), ring offsets, polygon offsets (shell first, then holes)."""
    h, w = free.shape
    pad = np.zeros((h + 2, w + 2), dtype=np.uint8)
    pad[1:-1, 1:-1] = free
    coords, offsets, label, area2, n_comp = trace(pad)
    del pad
    if n_comp == 0:
        return np.empty((0, 2)), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    # Order loops as polygons: per component its (only) counter-clockwise loop, then its holes.
    order = np.lexsort((area2 < 0, label))
    sizes = np.diff(offsets)[order]
    starts = offsets[:-1][order]
    ring_off = np.zeros(len(order) + 1, dtype=np.int64)
    np.cumsum(sizes, out=ring_off[1:])
    gather = np.repeat(starts - ring_off[:-1], sizes)
    gather += np.arange(ring_off[-1])
    shells = np.flatnonzero(area2[order] > 0)
    if len(shells) != n_comp or np.any(np.diff(label[order][shells]) == 0):
        raise RuntimeError("boundary tracing found a component without exactly one shell")
    poly_off = np.append(shells, len(order)).astype(np.int64)
    return coords[gather].astype(np.float64), ring_off, poly_off


def _mask_polygons(
    rings: tuple[np.ndarray, np.ndarray, np.ndarray], tol: float, report: Callable[[str], None]
) -> np.ndarray:
    """The traced polygons, simplified at ``tol`` > 0 straight from the tracer's arrays."""
    if len(rings[2]) == 1:
        return np.empty(0, dtype=object)
    if tol > 0:
        report("simplifying boundaries")
        return simplify_ragged(*rings, tol)
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, rings[0], rings[1:])


def _check_params(simplify: float, inflate: float) -> tuple[float, float]:
    """Validate the tolerances: finite and non-negative."""
    return finite_nonnegative(simplify, "simplify"), finite_nonnegative(inflate, "inflate")


class NoRoomError(CdtError):
    """The robot radius leaves no free space; ``largest`` is the largest radius that fits (px)."""

    def __init__(self, radius: float, largest: float):
        self.radius = radius
        self.largest = largest
        super().__init__(
            f"no free space left after inflation by the robot radius {radius:g} px "
            f"(largest radius that fits: {largest:g} px)"
        )


def _corner_distance(free: np.ndarray) -> np.ndarray:
    """Distance from each pixel corner (lattice point) to the nearest blocked pixel square.

    That nearest point is a corner of the square (or of the image border, all blocked): a
    Euclidean distance transform of the blocked corners. cv2's exact transform returns the
    float32 ``fl(sqrt(n))`` of the integer squared distance ``n``.
    """
    open_corner = np.zeros((free.shape[0] + 1, free.shape[1] + 1), dtype=np.uint8)
    open_corner[1:-1, 1:-1] = free[:-1, :-1] & free[:-1, 1:] & free[1:, :-1] & free[1:, 1:]
    return cv2.distanceTransform(open_corner, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def _all_corners(ok: np.ndarray) -> np.ndarray:
    """Pixels whose four corners are all ``ok`` (a lattice of one more row and column)."""
    return ok[:-1, :-1] & ok[:-1, 1:] & ok[1:, :-1] & ok[1:, 1:]


def _largest_fit(free: np.ndarray) -> float:
    """The largest radius (px, rounded down) at which ``_inflated_pixels`` keeps a pixel."""
    dist = _corner_distance(free)
    best = float(
        np.minimum(
            np.minimum(dist[:-1, :-1], dist[:-1, 1:]), np.minimum(dist[1:, :-1], dist[1:, 1:])
        ).max()
    )
    n = round(best * best)
    exact = math.sqrt(n) if n < _EXACT_SQUARES else best * (1 - RADIUS_REPORT_SLACK)
    return math.floor(exact * 1e4) / 1e4


def _clearance_kernel(need2: int) -> np.ndarray:
    """Offsets (dx, dy) between pixels whose squares are closer than sqrt(need2):
    max(|dx| - 1, 0)**2 + max(|dy| - 1, 0)**2 < need2, as a dilation kernel."""
    r = 1 + math.isqrt(need2 - 1)
    gap = np.maximum(np.abs(np.arange(-r, r + 1)) - 1, 0)
    return (gap[:, None] ** 2 + gap[None, :] ** 2 < need2).astype(np.uint8)


def _inflated_pixels(blocked: np.ndarray, radius: float) -> np.ndarray:
    """Free pixels (not ``blocked``) whose closed square keeps at least ``radius`` from every
    blocked pixel square (and from the image border); NoRoomError if none does.

    Exact: the squared distance between two pixel squares is an integer, compared with
    ceil(radius**2) in integers. Small radii dilate the blocked pixels with the kernel of all
    closer offsets (cheap for a few pixels); larger ones threshold the distance transform.
    """
    need2 = max(1, math.ceil(Fraction(radius) ** 2))
    blocked = np.ascontiguousarray(blocked, dtype=np.bool_)
    if need2 <= DILATE_MAX_SQUARED:
        near = cv2.dilate(
            blocked.view(np.uint8),
            _clearance_kernel(need2),
            borderType=cv2.BORDER_CONSTANT,
            borderValue=1,
        )
        kept = near == 0
    else:
        free = ~blocked
        if need2 < _EXACT_SQUARES:
            # fl32(sqrt(n)) is strictly increasing over the integers n < 2**22, and at least
            # 2048 above them: comparing it with fl32(sqrt(need2)) decides n >= need2 exactly.
            limit = np.sqrt(np.float32(need2))
        else:  # rounded up: a pixel within a millionth of the radius may be given up
            limit = np.float32(math.sqrt(min(need2, 2**200)) * (1 + 2**-20))
        kept = _all_corners(_corner_distance(free) >= limit)
    if not kept.any():
        raise NoRoomError(radius, _largest_fit(~blocked))
    return kept


def _simplified(polys: np.ndarray, tol: float, report: Callable[[str], None]) -> np.ndarray:
    """One-sided simplification (only free space is given up, at most ``tol`` deep)."""
    if tol <= 0 or len(polys) == 0:
        return polys
    report("simplifying boundaries")
    return np.asarray(simplify_polygons(list(polys), tol), dtype=object)


def _erode(polys: np.ndarray, radius: float, join_style: str) -> np.ndarray:
    """Erode each polygon by ``radius``: its eroded shell minus its dilated holes.

    Same result as a negative buffer of each polygon (erosion distributes over the set
    difference), but GEOS handles a shell with thousands of holes far faster this way: only
    holes whose dilations touch another are unioned (per polygon), the rest are subtracted as
    they are, all at once.
    """
    kw = {"quad_segs": QUAD_SEGS, "join_style": join_style}
    shells = shapely.buffer(shapely.polygons(shapely.get_exterior_ring(polys)), -radius, **kw)
    n_holes = shapely.get_num_interior_rings(polys)
    owner = np.repeat(np.arange(len(polys)), n_holes)
    if len(owner) == 0:
        return shells
    rings = shapely.get_rings(polys)
    is_hole = np.ones(len(rings), dtype=bool)
    is_hole[np.cumsum(np.concatenate(([0], n_holes[:-1] + 1)))] = False
    grown = shapely.buffer(shapely.polygons(rings[is_hole]), radius, **kw)
    left, right = shapely.STRtree(grown).query(grown, predicate="intersects")
    touching = np.zeros(len(grown), dtype=bool)
    touching[left[(owner[left] == owner[right]) & (left != right)]] = True
    pieces, piece_owner = [grown[~touching]], [owner[~touching]]
    for i in np.unique(owner[touching]):
        merged = shapely.get_parts(shapely.union_all(grown[touching & (owner == i)]))
        merged = merged[shapely.get_type_id(merged) == shapely.GeometryType.POLYGON]
        pieces.append(merged)
        piece_owner.append(np.full(len(merged), i))
    part_owner = np.concatenate(piece_owner)
    order = np.argsort(part_owner, kind="stable")
    parts, part_owner = np.concatenate(pieces)[order], part_owner[order]
    with_holes = np.unique(part_owner)
    cut = shapely.multipolygons(parts, indices=np.searchsorted(with_holes, part_owner))
    shells[with_holes] = shapely.difference(shells[with_holes], cut)
    return shells


def _parts(geoms: np.ndarray) -> np.ndarray:
    """The non-empty polygons of an array of (multi)polygons."""
    parts = shapely.get_parts(geoms)
    keep = (shapely.get_type_id(parts) == shapely.GeometryType.POLYGON) & (shapely.area(parts) > 0)
    return parts[keep]


def free_space_from_mask(
    occupied: np.ndarray,
    *,
    simplify: float = 1.0,
    inflate: float = 0.0,
    progress: Callable[[str], None] | None = None,
) -> list[shapely.Polygon]:
    """Conservative free-space polygons of an occupancy mask (True = blocked), pixel frame.

    One valid Polygon per connected component (free pixels connect through edges only),
    exterior counter-clockwise, holes clockwise. ``simplify`` and ``inflate`` are in pixels;
    ``simplify=0`` and ``inflate=0`` give exactly the union of the free pixel squares.
    Inflation erodes the free pixels on the raster (see ``_inflated_pixels``), then the
    result is traced and simplified like any mask; a radius at or below
    ``NEGLIGIBLE_RADIUS`` is no inflation, one that leaves nothing raises NoRoomError.
    """
    simplify, inflate = _check_params(simplify, inflate)
    occ = np.asarray(occupied)
    if occ.ndim != 2 or occ.shape[0] == 0 or occ.shape[1] == 0:
        raise CdtError(f"occupancy mask must be a non-empty 2D array, got shape {occ.shape}")
    if occ.dtype != np.bool_ and not np.issubdtype(occ.dtype, np.integer):
        raise CdtError(f"occupancy mask must be boolean, got dtype {occ.dtype}")
    big = occ.size > PROGRESS_PIXELS and progress is not None

    def report(msg: str) -> None:
        if big:
            progress(msg)

    occ = occ.astype(bool, copy=False)
    if inflate > NEGLIGIBLE_RADIUS and not occ.all():
        report("inflating obstacles")
        rings = _exact_rings(_inflated_pixels(occ, inflate))
    else:
        report("tracing free-space boundaries")
        rings = _exact_rings(~occ)
    tol = simplify + STAIRCASE_SLACK if simplify > 0 else 0.0
    return list(shapely.orient_polygons(_mask_polygons(rings, tol, report)))


def free_space_from_geometry(
    free: BaseGeometry, *, simplify: float = 0.0, inflate: float = 0.0
) -> list[shapely.Polygon]:
    """Conservative free-space polygons of given free-space geometry (in its own units).

    ``simplify=0`` and ``inflate=0`` return the polygons exactly as given (oriented: exterior
    counter-clockwise). Points where the geometry touches itself stay closed. Inflation is a
    GEOS offset (holes grown, shells shrunk by the circumscribed disc); a radius at or below
    ``NEGLIGIBLE_RADIUS`` times the geometry's extent is no inflation.
    """
    simplify, inflate = _check_params(simplify, inflate)
    if not isinstance(free, BaseGeometry):
        raise CdtError(f"free space must be a shapely geometry, got {type(free).__name__}")
    if not free.is_valid:
        raise CdtError(f"free-space geometry is invalid: {shapely.is_valid_reason(free)}")
    parts = shapely.get_parts(shapely.get_parts(free))
    if not np.all(shapely.get_type_id(parts) == shapely.GeometryType.POLYGON):
        raise CdtError("free-space geometry must consist of polygons only")
    parts = parts[~shapely.is_empty(parts)]
    if not np.all(np.isfinite(shapely.get_coordinates(parts))):
        raise CdtError("free-space geometry has non-finite coordinates")
    geoms = _simplified(parts, simplify, lambda _msg: None)
    if len(geoms) and inflate > 0:
        x0, y0, x1, y1 = shapely.total_bounds(geoms)
        extent = max(x1 - x0, y1 - y0)
        if inflate >= extent:
            return []  # no point of a shape is farther than its extent from its outside
        if inflate > NEGLIGIBLE_RADIUS * extent:
            # An offset leaves vertices within rounding of other edges (spikes whose two
            # sides end 1e-14 apart), which the dissection would node into pinches. Snap
            # rounding on a power-of-two grid 2**-30 of the extent keeps every vertex at
            # least half a grid step from edges it is not on; the offset grows by one step so
            # that the snapped boundary still keeps the radius.
            grid = 2.0 ** (math.floor(math.log2(extent)) - SNAP_BITS)
            eroded = _erode(geoms, inflate * INFLATE_FACTOR + grid, join_style="round")
            geoms = _parts(shapely.set_precision(eroded, grid))
    return list(shapely.orient_polygons(geoms))
