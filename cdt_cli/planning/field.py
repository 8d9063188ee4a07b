"""Exact distance fields: GetGoal's own value at every pixel centre of a grid.

Cells are rasterised with numpy scanlines (the x-extent of a convex cell on every pixel row,
widened by a hair); the compiled pass (``_field.pyx``) then evaluates GetGoal's closed
form, the very ``GoalEvaluator`` that answers single goals and batches, on every run: centres on or
near a cell's boundary are located exactly and take the minimum over every cell holding them,
centres strictly inside take the cell's own candidates. So every value equals
``init.get_goal(centre).length`` bit for bit. Bands of rows run in threads, one per core (the
compiled pass releases the GIL); memory is the output plus the runs, no Python work per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.tolerances import FIELD_REL_EPS
from cdt_cli.parallel import for_row_bands
from cdt_cli.planning._field import fill_rows

# Pixel centres this close to a cell (in pixels, relative to the grid size) are candidates,
# then decided exactly (``cdt_cli/planning/_field.pyx``).
REL_EPS = FIELD_REL_EPS


@dataclass(frozen=True)
class Grid:
    """Pixel centres ``origin + (c + 0.5, r + 0.5) * step`` in the map's local frame (a
    raster's pixel frame); ``north_up``: rows run toward lower y, ``origin`` is the top-left
    corner and centres are ``origin + (c + 0.5, -(r + 0.5)) * step`` (a vector map whose y
    points up, drawn and written as GIS tools show it).

    With ``frame`` (the map's), the grid is documented in the map's frame instead: its outer
    corner is ``frame.to_frame(origin)`` and its step ``frame.scale * step``, each rounded
    once, and the centres are that documented centre taken into the local frame as a goal
    is (``Frame.to_pixel``), so a pixel's value is ``get_goal`` at its documented centre bit
    for bit."""

    origin: tuple[float, float]
    step: float  # source pixels per grid pixel
    shape: tuple[int, int]  # (rows, cols)
    frame: Frame | None = None
    north_up: bool = False

    @property
    def steps(self) -> np.ndarray:
        """Signed local units per column and per row."""
        return np.array([self.step, -self.step if self.north_up else self.step], np.float64)

    def corner_and_step(self) -> tuple[np.ndarray, np.ndarray]:
        """The map-frame corner of pixel [0, 0] and the signed map units per column and row."""
        if self.frame is None:
            return np.asarray(self.origin, np.float64), self.steps
        corner = self.frame.to_frame(np.asarray(self.origin, np.float64))
        return corner, np.asarray(self.frame.scale, np.float64) * self.steps


def map_grid(
    m,
    *,
    shape: tuple[int, int] | None = None,
    scale: float = 1.0,
    resolution: float | None = None,
    north_up: bool = False,
) -> Grid:
    """The map's raster grid (``shape`` rows x cols, else the one it was built from), ``scale``
    times finer; a map without a raster (GeoJSON) uses square cells of ``resolution`` map
    units (default 1; metres for a lon/lat map) on multiples of it over its bounds, rows
    toward higher y, or with ``north_up`` (what GeoTIFF and ``cdt distance-field`` use) from
    the top (highest y) down.
    """
    if not (np.isfinite(scale) and scale > 0):
        raise CdtError(f"scale must be a positive number, got {scale}")
    if resolution is not None and not (np.isfinite(resolution) and resolution > 0):
        raise CdtError(f"resolution must be a positive number, got {resolution}")
    raster = shape if shape is not None else m.meta.get("raster_shape")
    if raster:
        h, w = (int(v) for v in raster)
        if h <= 0 or w <= 0:
            raise CdtError(f"grid shape must be positive, got {h} x {w}")
        origin = (0.0, 0.0)
        step = 1.0 / scale
        north_up = False
    else:  # cells of `resolution` planning units, on its multiples
        res = 1.0 if resolution is None else float(resolution)
        b = m.frame.to_frame(np.asarray(m.topology.bounds, np.float64).reshape(2, 2))
        lo, hi = np.floor(b.min(axis=0) / res) * res, np.ceil(b.max(axis=0) / res) * res
        north_up = north_up and m.frame.scale[1] > 0
        top_left = (lo[0], hi[1] if north_up else lo[1])
        origin = tuple(float(v) for v in m.frame.to_pixel(np.asarray(top_left)))
        w, h = (max(1, round(float(v))) for v in (hi - lo) / res)
        step = res / scale / m.unit
    rows, cols = max(1, round(h * scale)), max(1, round(w * scale))
    if rows * cols > 2**31:
        raise CdtError(f"a {rows} x {cols} field is too large (lower --scale or --resolution)")
    return Grid(origin, step, (rows, cols), m.frame, north_up)


def distance_field(
    init,
    *,
    shape: tuple[int, int] | None = None,
    scale: float = 1.0,
    resolution: float | None = None,
    north_up: bool = False,
    dtype=np.float32,
) -> np.ndarray:
    """Geodesic distance from the start at every pixel centre of the map's raster grid.

    ``shape`` (rows, cols) overrides the raster the map was built from; ``scale`` makes the grid
    that many times finer (or coarser, below 1); ``resolution``: a vector map's cell size in
    map units (``map_grid``). float32, inf in obstacles and in components the
    start cannot reach; each value equals ``init.get_goal(centre).length`` (computed in float64;
    ``dtype=np.float64`` keeps every digit).
    """
    grid = map_grid(init.map, shape=shape, scale=scale, resolution=resolution, north_up=north_up)
    return distance_on_grid(init, grid, dtype=dtype)


def field_georef(m, grid: Grid) -> dict:
    """Where a grid's pixels lie in the map's frame (for sidecars and GeoTIFF tags).

    ``origin``: the map-frame point of pixel [0, 0]'s outer corner; ``step``: signed map units
    per column (x) and per row (y; negative in a world frame, whose y points up).
    """
    corner, step = grid.corner_and_step()
    return {
        "origin": corner.tolist(),
        "step": step.tolist(),
        "shape": list(grid.shape),
        "frame": m.frame.to_dict(),
        **({"crs": grid_crs(m)} if m.crs is not None else {}),
    }


def grid_crs(m) -> dict:
    """The CRS a field's grid is in: the map's, or for a lon/lat map its local projection
    (``epsg`` None then; ``wkt`` names it)."""
    c = m.crs
    if c.planning is not None:
        return {"name": "local azimuthal equidistant", "epsg": None, "wkt": c.planning}
    return {"name": c.name, "epsg": c.epsg}


def grid_centres(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Local-frame x of every grid column and y of every grid row (of the documented centres
    when the grid has a frame)."""
    rows, cols = grid.shape
    corner, step = grid.corner_and_step()
    u = corner[0] + (np.arange(cols) + 0.5) * step[0]
    v = corner[1] + (np.arange(rows) + 0.5) * step[1]
    if grid.frame is None:
        return u, v
    fo, fs = grid.frame.origin, grid.frame.scale
    return (u - fo[0]) / fs[0], (v - fo[1]) / fs[1]  # Frame.to_pixel, axis by axis


def distance_on_grid(init, grid: Grid, *, dtype=np.float32) -> np.ndarray:
    """``distance_field`` on any grid of the map's local frame (e.g. a picture's pixels), in
    the map's units."""
    m = init.map
    t = m.topology
    rows, cols = grid.shape
    kind = np.dtype(dtype)
    # values are computed in float64 and rounded once, as ``get_goal(...).length`` would be
    work = kind if kind in (np.dtype(np.float32), np.dtype(np.float64)) else np.dtype(np.float64)
    out = np.empty((rows, cols), work)  # every row is written by the band that owns it
    xs, ys = grid_centres(grid)
    scale, shift = _grid_affine(grid)
    cell, row, lo, hi = _cell_rows(t, t.corners * scale + shift, grid.shape)
    row_ptr = np.searchsorted(row, np.arange(rows + 1)).astype(np.int64)
    planner = init.planner
    unit = float(m.unit)
    cost = np.bincount(row, (hi - lo + 1) * (np.diff(init.candidates.ptr)[cell] + 1), rows)

    stop = np.zeros(1, np.uint8)  # set on an interrupt: the other bands end at their next row

    def band(rows: slice) -> None:
        fill_rows(planner, xs, ys, row_ptr, cell, lo, hi, unit, out, rows.start, rows.stop, stop)

    for_row_bands(band, cost + cols, stop=stop)
    return out if work == kind else out.astype(kind)


def _grid_affine(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """(scale, shift) with grid = local * scale + shift: pixel centre (r, c) sits at (c, r)."""
    scale = 1.0 / grid.steps
    shift = -np.asarray(grid.origin) * scale - 0.5
    return scale, shift


def _cell_rows(t, corners: np.ndarray, shape: tuple[int, int]):
    """(cell, row, first column, last column) of every row run of pixel centres that may lie
    in a cell (the cell's closure widened by a hair, by intersecting each row with the cell's
    edges), sorted by row; runs holding no centre are left out."""
    rows, cols = shape
    eps = REL_EPS * max(rows, cols, 1)
    counts = np.diff(t.cell_ptr)
    cell_of = np.repeat(np.arange(t.n_cells), counts)
    p, q = corners[t.cell_corners], corners[t.cell_corners[t.cell_edge_next()]]
    ylo, yhi = np.minimum(p[:, 1], q[:, 1]), np.maximum(p[:, 1], q[:, 1])
    r0 = np.maximum(np.ceil(ylo - eps), 0).astype(np.int64)
    r1 = np.minimum(np.floor(yhi + eps), rows - 1).astype(np.int64)
    n = np.where((yhi > ylo) & (r1 >= r0), r1 - r0 + 1, 0)
    edge = np.repeat(np.arange(len(p)), n)
    row = r0[edge] + np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    pe, qe = p[edge], q[edge]
    s = np.clip((row - pe[:, 1]) / (qe[:, 1] - pe[:, 1]), 0.0, 1.0)
    x = pe[:, 0] + s * (qe[:, 0] - pe[:, 0])
    key = row * t.n_cells + cell_of[edge]
    if not len(key):  # no cell meets the grid
        return (
            np.zeros(0, np.int32),
            np.zeros(0, np.int32),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
        )
    order = np.argsort(key, kind="stable")
    key, x = key[order], x[order]
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    lo = np.maximum(np.ceil(np.minimum.reduceat(x, first) - eps), 0)
    hi = np.minimum(np.floor(np.maximum.reduceat(x, first) + eps), cols - 1)
    row, cell = np.divmod(key[first], t.n_cells)
    keep = hi >= lo
    return (
        cell[keep].astype(np.int32),
        row[keep].astype(np.int32),
        lo[keep].astype(np.int64),
        hi[keep].astype(np.int64),
    )
