"""build-map as a library call: source -> conservative polygons -> convex dissection.

Geometry libraries are imported here and only here (plus the modules this calls), so that
loading a saved map and answering queries stays light.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from fractions import Fraction

import numpy as np

from cdt_cli.budget import DEFAULT_MAX_VERTICES, check_max_vertices, check_vertices
from cdt_cli.errors import CdtError, finite_nonnegative
from cdt_cli.geometry._polygons import blocked_runs
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.polygons import NoRoomError, free_space_from_geometry, free_space_from_mask
from cdt_cli.io.readers import Source
from cdt_cli.mesh.dissection import DEFAULT_METHOD, dissect
from cdt_cli.mesh.topology import Topology


def build_topology(
    source: Source,
    *,
    simplify: float | None = None,
    inflate: float = 0.0,
    method: str = DEFAULT_METHOD,
    max_vertices: int = DEFAULT_MAX_VERTICES,
    progress: Callable[[str], None] | None = None,
) -> tuple[Topology, Frame, dict[str, float]]:
    """The convex-dissection topology of a map in its local frame, that frame, and seconds per
    stage.

    The topology is built and stored in a *local frame* (``local_frame``), never in the map's
    own coordinates, so that a map in UTM metres or at a scale of 1e-6 is planned exactly like
    the same map in pixels. ``simplify`` is in pixels for rasters (default 1) and in the map's
    units for GeoJSON (default 0: planned exactly as given); ``inflate`` (robot radius) is in
    the map's units. A map with more than ``max_vertices`` free-space vertices is refused as
    soon as they are counted (``cdt_cli.budget``).
    """
    max_vertices = check_max_vertices(max_vertices)
    inflate = finite_nonnegative(inflate, "--inflate")
    if simplify is not None:
        simplify = finite_nonnegative(simplify, "--simplify")
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    frame = local_frame(source)
    unit = abs(frame.scale[0])
    if progress is not None:
        progress("tracing and simplifying free-space boundaries")
    if source.occupied is not None:
        # inflation merges obstacles: then only the traced count is known; and a raster too
        # small to reach the budget whatever its pixels needs no count
        if inflate == 0 and vertex_floor_bound(source.occupied, max_vertices) > max_vertices:
            check_vertices(
                raster_vertex_floor(source.occupied),
                max_vertices,
                raster=True,
                when="or more (counted before tracing)",
            )
        try:
            polys = free_space_from_mask(
                source.occupied,
                simplify=1.0 if simplify is None else simplify,
                inflate=inflate / unit,
                progress=progress,
            )
        except NoRoomError as e:
            if unit == 1.0:
                raise
            units = "m" if frame.name == "world" else "map units"
            raise CdtError(
                f"no free space left after inflation by the robot radius {inflate:g} {units} "
                f"(largest radius that fits: {e.largest * unit:g} {units})"
            ) from None
        check_vertices(
            vertex_count(polys), max_vertices, raster=True, when="after tracing and simplifying"
        )
        h, w = source.occupied.shape
        bounds = (0.0, 0.0, float(w), float(h))
    else:
        import shapely

        given = vertex_count(shapely.get_parts(source.free_space))
        if not simplify:  # nothing will drop vertices: refuse before any geometry work
            check_vertices(given, max_vertices, raster=False, when="as read")
        free = shapely.transform(source.free_space, frame.to_pixel)
        polys = free_space_from_geometry(
            free, simplify=(simplify or 0.0) / unit, inflate=inflate / unit
        )
        check_vertices(vertex_count(polys), max_vertices, raster=False, when="after simplifying")
        bounds = tuple(float(v) for v in free.bounds)
    times["polygons"] = time.perf_counter() - t0
    if not polys:
        what = "after inflation by the robot radius" if inflate > 0 else "in the map"
        raise CdtError(f"no free space left {what}")
    if progress is not None:
        progress("convex dissection")
    t1 = time.perf_counter()
    topo = dissect(polys, bounds, method=method, valid=True)  # free_space_from_* checked them
    times["dissection"] = time.perf_counter() - t1
    return topo, frame, times


def vertex_count(polys) -> int:
    """Distinct vertices of polygons: their coordinates less each ring's closing repeat."""
    import shapely

    polys = np.asarray(polys, dtype=object)
    if not len(polys):
        return 0
    rings = len(polys) + int(shapely.get_num_interior_rings(polys).sum())
    return int(shapely.get_num_coordinates(polys).sum()) - rings


def vertex_floor_bound(blocked: np.ndarray, limit: int) -> int:
    """An upper bound of ``raster_vertex_floor(blocked)``, far cheaper, so that a raster that
    cannot reach the budget skips the count: the Euler number is at most the obstacle
    components, which are at most one a 2 x 2 block of pixel corners (from the shape alone,
    enough when that is within ``limit``) and, but for the frame's, each hold a horizontal run
    of blocked pixels (one pass over the rows)."""
    h, w = blocked.shape
    most = (h + 1) * (w + 1) // 4
    if 3 * (most + 2) <= limit:
        return 3 * (most + 2)
    runs = blocked_runs(np.ascontiguousarray(blocked).view(np.uint8))
    return 3 * (min(runs, most) + 2)


#: Pixels per strip of ``raster_vertex_floor`` (bounds its temporary arrays, about 8 B each).
_STRIP_PIXELS = 1 << 22


def raster_vertex_floor(blocked: np.ndarray) -> int:
    """At least this many free-space vertices come out of tracing and simplifying ``blocked``,
    found in one pass over its 2 x 2 windows, before tracing allocates anything by vertices.

    Free space is traced as 4-connected free pixels, obstacles as 8-connected blocked pixels
    (corner contacts block) framed by blocked pixels (outside the image). The Euler number E
    of that framed blocked set (Gray's bit quads: windows with one, three, or two diagonal
    blocked pixels) is C - F, its components less the free components it encloses; the free
    space then has F exterior rings and C - 1 holes, E + 2F - 1 >= E + 1 rings (F >= 1 when
    any pixel is free). Simplification keeps every ring (it only gives free space up, never
    drops or joins an obstacle) with 3 vertices at least, hence 3 (E + 1).
    """
    h, w = blocked.shape
    step = max(1, _STRIP_PIXELS // (w + 2))
    q1 = q3 = qd = 0
    for r in range(-1, h, step):  # window rows r, r + 1 of the image framed by blocked pixels
        lo, hi = max(r, 0), min(r + step + 1, h)
        rows = np.ones((min(r + step + 1, h + 1) - r, w + 2), dtype=np.uint8)
        rows[lo - r : hi - r, 1:-1] = blocked[lo:hi]
        a, b, c, d = rows[:-1, :-1], rows[:-1, 1:], rows[1:, :-1], rows[1:, 1:]
        s = a + b + c + d
        q1 += int(np.count_nonzero(s == 1))
        q3 += int(np.count_nonzero(s == 3))
        qd += int(np.count_nonzero((s == 2) & (a == d)))
    # of the windows straddling the frame's outer edge only its 4 corners count (one pixel)
    q1 += 4
    euler = (q1 - q3 - 2 * qd) // 4
    return 3 * max(euler + 1, 0)


def local_frame(source: Source) -> Frame:
    """The frame a map is planned in, as the affine map local -> the map's own coordinates.

    A raster is planned in its pixel frame (small exact numbers whatever its georeferencing).
    A GeoJSON map is scaled by a power of two to an extent of 512-1024, and translated, axis by
    axis, only where that is exact (``exact_shift``): so every coordinate of the map, and every
    goal, start or query in its box, is the same number in both frames up to that power of two,
    and a point on an edge (or a hair off it) stays there whatever the map's position or units.
    """
    if source.occupied is not None:
        return source.frame
    xmin, ymin, xmax, ymax = (float(v) for v in source.free_space.bounds)
    extent = max(xmax - xmin, ymax - ymin)
    if not (math.isfinite(extent) and extent > 0):
        raise CdtError("the GeoJSON free space has no extent")
    step = 2.0 ** (math.floor(math.log2(extent)) - 9)
    if not (math.isfinite(step) and step > 0):
        raise CdtError(f"the GeoJSON map's extent {extent:g} is out of range")
    return Frame(
        source.frame.name, (exact_shift(xmin, xmax), exact_shift(ymin, ymax)), (step, step)
    )


def exact_shift(lo: float, hi: float) -> float:
    """The translation of one axis spanning [lo, hi]: the end nearer zero when subtracting it
    is exact for every float of [lo, hi], else 0 (an axis straddling 0, or a map wide against
    its distance from 0).

    The floats of [lo, hi] (one sign) are multiples of u, the ulp of that end, so x - end is
    exact while |x - end| < 2^53 u; and a point beyond the box maps beyond it too (rounding is
    monotone and nothing rounds onto the box's far side), so no goal outside lands on an edge.
    """
    if lo <= 0.0 <= hi:
        return 0.0
    end = lo if lo > 0.0 else hi
    span = Fraction(hi) - Fraction(lo)
    return end if span < 2**53 * Fraction(math.ulp(end)) else 0.0


def summary(topo: Topology) -> dict[str, int]:
    """The counts build-map reports (the companion paper's Table I, and more)."""
    return {
        "components": topo.n_components,
        "holes": int(topo.component_holes.sum()),
        # the obstacles' and the boundary's vertices; the dissection's own Steiner points
        # (cdt_cli/mesh/fans.py) are counted apart
        "vertices": len(topo.ring_corners),
        "steiner_points": len(topo.corners) - len(topo.ring_corners),
        "reflex_vertices": int(topo.corner_reflex.sum()),
        "cells": topo.n_cells,
        "cutlines": topo.n_cutlines,
    }
