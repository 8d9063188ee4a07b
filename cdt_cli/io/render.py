"""Pictures of a map's topology: obstacles, free space, cells and cutlines, plus a legend.

Layers are separate functions on a :class:`MapCanvas`, which owns the image and the transform
from the map's local frame (a raster's pixel frame) to image pixels: the base (free space,
cells, walls, cutlines), then the plan overlays (an exact distance heatmap with iso-distance
lines, encoding-set pieces on the cutlines coloured by root, optimal paths, the start or
sources), then a legend and a colour bar.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from cdt_cli.errors import point_text
from cdt_cli.io.container import atomic_write_bytes
from cdt_cli.mesh.topology import Topology

if TYPE_CHECKING:
    from cdt_cli.api import GoalResult, Init

Colour = tuple[int, int, int]  # BGR

OBSTACLE: Colour = (55, 55, 55)
FREE: Colour = (242, 242, 242)
WALL: Colour = (70, 70, 190)
CUTLINE: Colour = (140, 80, 30)
TEXT: Colour = (30, 30, 30)
ISO_LINE: Colour = (25, 25, 25)
START: Colour = (255, 255, 255)
PATH: Colour = (20, 20, 20)
PATH_HALO: Colour = (255, 255, 255)
GOAL: Colour = (20, 20, 20)
# Soft qualitative colours (ColorBrewer Set3 without its grey), BGR.
CELL_PALETTE: tuple[Colour, ...] = (
    (199, 211, 141),
    (179, 255, 255),
    (218, 186, 190),
    (114, 128, 251),
    (211, 177, 128),
    (98, 180, 253),
    (105, 222, 179),
    (229, 205, 252),
    (189, 128, 188),
    (197, 235, 204),
    (111, 237, 255),
)
CELL_ALPHA = 0.5

_SHIFT = 4  # fractional bits of cv2 drawing coordinates: lines land where they belong
_ONE = 1 << _SHIFT
_LEGEND_ROW = 26


def _fixed(pts: np.ndarray) -> np.ndarray:
    """Image coordinates (float) as cv2's fixed-point int32 points."""
    return np.round(np.asarray(pts, np.float64) * _ONE).astype(np.int32).reshape(-1, 1, 2)


def draw_polyline(
    img: np.ndarray,
    pts: np.ndarray,
    colour: Colour,
    *,
    thickness: int = 1,
    closed: bool = False,
) -> None:
    """Anti-aliased polyline through image coordinates ``pts`` (n, 2), in place."""
    cv2.polylines(img, [_fixed(pts)], closed, colour, thickness, cv2.LINE_AA, _SHIFT)


def draw_segments(img: np.ndarray, segs: np.ndarray, colour: Colour, *, thickness: int = 1) -> None:
    """Many segments (n, 2, 2) in image coordinates in one call, in place."""
    if len(segs):
        fixed = np.round(np.asarray(segs, np.float64) * _ONE).astype(np.int32)
        cv2.polylines(img, list(fixed), False, colour, thickness, cv2.LINE_AA, _SHIFT)


def draw_polygon(img: np.ndarray, pts: np.ndarray, colour: Colour) -> None:
    """Filled polygon (any simple ring) in image coordinates, in place."""
    cv2.fillPoly(img, [_fixed(pts)], colour, cv2.LINE_8, _SHIFT)


def draw_points(img: np.ndarray, pts: np.ndarray, colour: Colour, *, radius: int = 3) -> None:
    """Filled discs of ``radius`` image pixels at image coordinates ``pts`` (n, 2), in place."""
    for x, y in _fixed(pts).reshape(-1, 2):
        cv2.circle(img, (int(x), int(y)), radius * _ONE, colour, -1, cv2.LINE_AA, _SHIFT)


@dataclass
class MapCanvas:
    """An image of the map area and the transform from the map's local frame (a raster's pixel
    frame) to image pixels.

    Image coordinates follow cv2: the centre of pixel (row r, column c) is (c, r), so a map
    point at source-pixel position p lands at ``(p - origin) * scale - 0.5``. ``north_up``
    (a vector map, whose local y points up) mirrors rows: y grows toward the top.
    """

    image: np.ndarray  # (h, w, 3) BGR uint8
    scale: float  # image pixels per local unit (a raster pixel)
    origin: tuple[float, float]  # local coordinates of the image's top-left corner
    north_up: bool = False

    @property
    def _sign(self) -> np.ndarray:
        return np.array([1.0, -1.0 if self.north_up else 1.0])

    @classmethod
    def fit(
        cls,
        bounds: Sequence[float] | np.ndarray,
        *,
        raster_shape: tuple[int, int] | None = None,
        max_size: int = 2000,
        min_size: int = 600,
        north_up: bool = False,
    ) -> MapCanvas:
        """A blank canvas covering the raster (if given) or the map bounds.

        The long side is the source size clamped to [min_size, max_size] so that small maps are
        enlarged to be readable and huge ones shrunk to stay light.
        """
        if raster_shape is not None:
            lo, hi = np.zeros(2), np.array([raster_shape[1], raster_shape[0]], np.float64)
        else:
            lo, hi = np.asarray(bounds, np.float64)[:2], np.asarray(bounds, np.float64)[2:]
        span = np.maximum(hi - lo, 1e-12)
        long_side = float(span.max())
        target = min(max_size, max(long_side, min(min_size, max_size)))
        scale = target / long_side
        w, h = (max(1, round(float(s) * scale)) for s in span)
        image = np.empty((h, w, 3), np.uint8)
        image[:] = OBSTACLE
        return cls(image, scale, (float(lo[0]), float(hi[1] if north_up else lo[1])), north_up)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in image pixels."""
        return self.image.shape[1], self.image.shape[0]

    def to_image(self, xy: np.ndarray) -> np.ndarray:
        """Local-frame points (..., 2) -> image coordinates (float, cv2 convention)."""
        return (
            np.asarray(xy, np.float64) - np.asarray(self.origin)
        ) * self._sign * self.scale - 0.5

    def to_map(self, ij: np.ndarray) -> np.ndarray:
        """Image coordinates (..., 2) -> local-frame points: e.g. every pixel centre."""
        return (np.asarray(ij, np.float64) + 0.5) / self.scale * self._sign + np.asarray(
            self.origin
        )

    def pixel_centres(self) -> np.ndarray:
        """(h, w, 2) local-frame coordinates of the centre of every image pixel."""
        w, h = self.size
        cols, rows = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        return self.to_map(np.stack([cols, rows], axis=-1))

    def polyline(
        self, xy: np.ndarray, colour: Colour, *, thickness: int = 1, closed: bool = False
    ) -> None:
        draw_polyline(self.image, self.to_image(xy), colour, thickness=thickness, closed=closed)

    def segments(self, segs: np.ndarray, colour: Colour, *, thickness: int = 1) -> None:
        draw_segments(self.image, self.to_image(segs), colour, thickness=thickness)

    def polygon(self, xy: np.ndarray, colour: Colour) -> None:
        draw_polygon(self.image, self.to_image(xy), colour)

    def points(self, xy: np.ndarray, colour: Colour, *, radius: int = 3) -> None:
        draw_points(self.image, self.to_image(xy), colour, radius=radius)

    @property
    def mark(self) -> int:
        """Marker radius in image pixels: visible at a glance on small and large pictures."""
        return max(4, round(max(self.size) / 160))

    @property
    def line(self) -> int:
        """Thickness of overlay lines (paths, pieces), growing with the picture."""
        return max(2, round(max(self.size) / 450))


def draw_occupancy(canvas: MapCanvas, occupied: np.ndarray) -> None:
    """Paint a raster (True = obstacle) over the whole canvas, pixels kept square and crisp."""
    occupied = np.asarray(occupied)
    if occupied.ndim != 2:
        raise ValueError(f"occupied must be a 2D mask, got shape {occupied.shape}")
    w, h = canvas.size
    small = np.where(occupied.astype(bool)[..., None], OBSTACLE, FREE).astype(np.uint8)
    canvas.image[:] = cv2.resize(small, (w, h), interpolation=cv2.INTER_NEAREST)


def _ring_area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def draw_free_space(canvas: MapCanvas, t: Topology) -> None:
    """Free space light, holes dark, from the rings (largest first, so islands in holes show)."""
    rings = [t.corners[t.ring(j)] for j in range(len(t.ring_ptr) - 1)]
    for j in sorted(range(len(rings)), key=lambda j: -_ring_area(rings[j])):
        canvas.polygon(rings[j], OBSTACLE if t.ring_is_hole[j] else FREE)


def cell_colours(t: Topology, palette_size: int = len(CELL_PALETTE)) -> np.ndarray:
    """Palette index per cell, greedy so that cells sharing a cutline differ where possible."""
    pairs = np.concatenate([t.cutline_cells, t.cutline_cells[:, ::-1]])
    order = np.argsort(pairs[:, 0], kind="stable")
    neighbours = pairs[order, 1].tolist()
    ptr = np.searchsorted(pairs[order, 0], np.arange(t.n_cells + 1)).tolist()
    colours = [-1] * t.n_cells
    for i in range(t.n_cells):
        used = {colours[j] for j in neighbours[ptr[i] : ptr[i + 1]]}
        colours[i] = next((c for c in range(palette_size) if c not in used), i % palette_size)
    return np.asarray(colours, np.int64)


def draw_cells(canvas: MapCanvas, t: Topology, *, alpha: float = CELL_ALPHA) -> None:
    """Tint every cell with a soft colour, neighbours distinct, blended over the background."""
    layer = canvas.image.copy()
    colours = cell_colours(t)
    pts = _fixed(canvas.to_image(t.corners)).reshape(-1, 2)
    ptr = t.cell_ptr
    for i in range(t.n_cells):
        poly = pts[t.cell_corners[ptr[i] : ptr[i + 1]]]
        cv2.fillConvexPoly(layer, poly, CELL_PALETTE[colours[i]], cv2.LINE_8, _SHIFT)
    cv2.addWeighted(layer, alpha, canvas.image, 1.0 - alpha, 0.0, dst=canvas.image)


def draw_walls(canvas: MapCanvas, t: Topology, colour: Colour = WALL) -> None:
    """Outline the free-space boundary rings."""
    for j in range(len(t.ring_ptr) - 1):
        canvas.polyline(t.corners[t.ring(j)], colour, closed=True)


def draw_cutlines(canvas: MapCanvas, t: Topology, colour: Colour = CUTLINE) -> None:
    """Every cutline as a thin line."""
    canvas.segments(t.corners[t.cutlines], colour)


def nice_step(span: float, count: int = 8) -> float:
    """A round interval (1, 2 or 5 times a power of ten) giving about ``count`` steps."""
    if not (np.isfinite(span) and span > 0):
        return 1.0
    raw = span / count
    power = 10.0 ** np.floor(np.log10(raw))
    return float(next(m * power for m in (1, 2, 5, 10) if m * power >= raw))


def distance_colours(field: np.ndarray, vmax: float) -> np.ndarray:
    """BGR viridis colours of a distance field (0 dark blue -> vmax yellow); any colour where
    the field is inf (the caller keeps its background there)."""
    scaled = np.nan_to_num(np.asarray(field, np.float64) / max(vmax, 1e-300), posinf=1.0)
    grey = np.round(np.clip(scaled, 0.0, 1.0) * 255).astype(np.uint8)
    return cv2.applyColorMap(grey, cv2.COLORMAP_VIRIDIS)


def iso_lines(field: np.ndarray, step: float) -> np.ndarray:
    """Mask of the pixels where the field crosses a multiple of ``step`` to its right or below."""
    band = np.floor(np.where(np.isfinite(field), field, -1.0) / step)
    finite = np.isfinite(field)
    edge = np.zeros(field.shape, bool)
    for a, b in (
        ((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
        ((slice(1, None), slice(None)), (slice(None, -1), slice(None))),
    ):
        change = (band[a] != band[b]) & finite[a] & finite[b]
        edge[b] |= change
    return edge


def draw_distance(
    canvas: MapCanvas, field: np.ndarray, *, vmax: float | None = None, step: float | None = None
) -> tuple[float, float]:
    """Paint a distance field sampled at the canvas's pixel centres (inf keeps the background)
    with iso-distance lines at a round interval; returns (vmax, step) for the colour bar."""
    field = np.asarray(field, np.float64)
    if field.shape != canvas.image.shape[:2]:
        raise ValueError(f"field shape {field.shape} is not the canvas's {canvas.image.shape[:2]}")
    finite = np.isfinite(field)
    top = float(field[finite].max()) if finite.any() else 1.0
    step = step or nice_step(top)
    vmax = vmax or max(top, step)
    colours = distance_colours(field, vmax)
    canvas.image[finite] = colours[finite]
    lines = iso_lines(field, step)
    canvas.image[lines] = (0.45 * canvas.image[lines] + 0.55 * np.array(ISO_LINE)).astype(np.uint8)
    return vmax, step


def canvas_field(canvas: MapCanvas, init: Init) -> np.ndarray:
    """The exact distance from the start at every pixel centre of the canvas (float64)."""
    from cdt_cli.planning.field import Grid, distance_on_grid

    grid = Grid(canvas.origin, 1.0 / canvas.scale, canvas.image.shape[:2], north_up=canvas.north_up)
    return distance_on_grid(init, grid, dtype=np.float64)


def unreached_free(canvas: MapCanvas, init: Init, field: np.ndarray) -> bool:
    """Whether some canvas pixel is free space the start cannot reach (for the legend)."""
    inf = ~np.isfinite(field)
    return bool(inf.any() and (init.map.locate_local(canvas.pixel_centres()[inf]) >= 0).any())


def root_colour(root: int) -> Colour:
    """A saturated colour per root id, spread around the hue circle (golden-ratio steps), so
    that neighbouring pieces from different roots differ."""
    hue = int((root * 0.6180339887 % 1.0) * 180)
    hsv = np.array([[[hue, 230, 225]]], np.uint8)
    b, g, r = cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0, 0].tolist()
    return (b, g, r)


def piece_segments(t: Topology, init: Init) -> tuple[np.ndarray, np.ndarray]:
    """Every encoding-set piece as a segment of its cutline (n, 2, 2) and its root id (n,)."""
    a = init.arrays
    cut = np.repeat(np.arange(t.n_cutlines), np.diff(a["piece_ptr"]))
    p, q = t.corners[t.cutlines[cut, 0]], t.corners[t.cutlines[cut, 1]]
    ts = a["piece_t"]
    segs = np.stack([p + ts[:, :1] * (q - p), p + ts[:, 1:2] * (q - p)], axis=1)
    return segs, np.asarray(a["piece_root"], np.int64)


def draw_pieces(canvas: MapCanvas, t: Topology, init: Init, *, thickness: int | None = None) -> int:
    """Encoding-set pieces on the cutlines, coloured by root, and each root as a small dot of
    the same colour; returns the number of distinct roots."""
    segs, roots = piece_segments(t, init)
    xy = np.vstack([t.corners, init._local_starts()])
    for r in np.unique(roots).tolist():
        colour = root_colour(r)
        canvas.segments(segs[roots == r], colour, thickness=thickness or canvas.line)
        canvas.points(xy[r][None], colour, radius=max(2, canvas.mark // 2))
    return len(np.unique(roots))


def draw_start(canvas: MapCanvas, start: Sequence[float]) -> None:
    """The start: a white disc in a dark ring."""
    xy = np.asarray(start, np.float64)[None]
    canvas.points(xy, TEXT, radius=canvas.mark + 2)
    canvas.points(xy, START, radius=canvas.mark)


def draw_paths(canvas: MapCanvas, results: Sequence[GoalResult], to_local) -> None:
    """Optimal paths (a white halo under a dark line, so they read over coloured pieces) and
    their goals; an unreachable goal is a cross. The canvas is in the map's local frame:
    ``to_local`` converts a goal given in the map's frame."""
    for r in results:
        if r.local_path is not None:
            canvas.polyline(r.local_path, PATH_HALO, thickness=canvas.line + 4)
    for r in results:
        if r.local_path is not None:
            canvas.polyline(r.local_path, PATH, thickness=canvas.line + 1)
    for r in results:
        g = to_local(np.asarray(r.goal, np.float64)[None])
        if r.reachable:
            canvas.points(g, PATH_HALO, radius=canvas.mark + 1)
            canvas.points(g, GOAL, radius=canvas.mark - 1)
        else:
            (x, y), k = canvas.to_image(g)[0], canvas.mark
            for sx in (-1, 1):
                seg = np.array([[x - k, y - sx * k], [x + k, y + sx * k]])
                draw_polyline(canvas.image, seg, GOAL, thickness=canvas.line)


def add_scale_bar(image: np.ndarray, per_px: float, units: str) -> np.ndarray:
    """A copy of ``image`` with a strip below it holding a scale bar: a round length (about a
    fifth of the width) in the map's units, ``per_px`` of them an image pixel. Below the map,
    so that it hides nothing on it."""
    w = image.shape[1]
    length = nice_step(w * per_px / 5, 1)
    bar = max(1, round(length / per_px))
    font, font_scale = cv2.FONT_HERSHEY_SIMPLEX, 0.45
    strip = np.full((30, w, 3), 255, np.uint8)
    cv2.rectangle(strip, (10, 18), (10 + bar, 21), TEXT, -1)
    for x in (10, 10 + bar):
        cv2.line(strip, (x, 14), (x, 21), TEXT, 1)
    label = f"{length:g} {units}"
    cv2.putText(strip, label, (18 + bar, 23), font, font_scale, TEXT, 1, cv2.LINE_AA)
    return np.vstack([image, strip])


def add_colour_bar(image: np.ndarray, vmax: float, step: float, units: str) -> np.ndarray:
    """A copy of ``image`` with a horizontal viridis bar below it, ticks every ``step``."""
    w = image.shape[1]
    font, font_scale = cv2.FONT_HERSHEY_SIMPLEX, 0.45
    strip = np.full((66, w, 3), 255, np.uint8)
    x0, x1, y0, y1 = 12, w - 12, 8, 24
    ramp = np.linspace(0.0, vmax, max(x1 - x0, 1))[None, :].repeat(y1 - y0, axis=0)
    strip[y0:y1, x0:x1] = distance_colours(ramp, vmax)
    cv2.rectangle(strip, (x0, y0), (x1 - 1, y1 - 1), TEXT, 1)
    ticks = np.arange(0.0, vmax + 1e-9 * vmax, step)
    every = max(1, int(np.ceil(len(ticks) * 60 / max(x1 - x0, 1))))
    for i, v in enumerate(ticks.tolist()):
        x = x0 + round(v / vmax * (x1 - x0 - 1))
        cv2.line(strip, (x, y1), (x, y1 + 4), TEXT, 1)
        if i % every == 0:
            label = f"{v:g}"
            tw = cv2.getTextSize(label, font, font_scale, 1)[0][0]
            tx = min(max(x - tw // 2, 2), w - tw - 2)
            cv2.putText(strip, label, (tx, y1 + 18), font, font_scale, TEXT, 1, cv2.LINE_AA)
    caption = f"distance from the start ({units}); lines every {step:g}"
    cv2.putText(strip, caption, (x0, y1 + 37), font, font_scale, TEXT, 1, cv2.LINE_AA)
    return np.vstack([image, strip])


def add_legend(image: np.ndarray, entries: Sequence[tuple[str, Colour | None]]) -> np.ndarray:
    """A copy of ``image`` with a light strip below it: a swatch (if any) and text per entry."""
    w = image.shape[1]
    font, font_scale, thick = cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1
    placed, x, row = [], 8, 0
    for text, colour in entries:
        width = cv2.getTextSize(text, font, font_scale, thick)[0][0] + (18 if colour else 0)
        if x > 8 and x + width > w - 8:
            x, row = 8, row + 1
        placed.append((x, row, text, colour))
        x += width + 16
    strip = np.full(((row + 1) * _LEGEND_ROW + 4, w, 3), 255, np.uint8)
    for x, row, text, colour in placed:
        y = row * _LEGEND_ROW + 19
        if colour:
            cv2.rectangle(strip, (x, y - 11), (x + 12, y + 1), colour, -1)
            cv2.rectangle(strip, (x, y - 11), (x + 12, y + 1), TEXT, 1)
            x += 18
        cv2.putText(strip, text, (x, y), font, font_scale, TEXT, thick, cv2.LINE_AA)
    return np.vstack([image, strip])


def topology_legend(t: Topology, *, tinted: bool = True) -> list[tuple[str, Colour | None]]:
    """Legend entries with the topology's counts (a cell swatch when the cells are tinted)."""
    return [
        (f"free components: {t.n_components}", FREE),
        (f"obstacle holes: {int(np.sum(t.component_holes))}", OBSTACLE),
        (f"cells: {t.n_cells}", CELL_PALETTE[0] if tinted else None),
        (f"cutlines: {t.n_cutlines}", CUTLINE),
        (f"wall rings: {len(t.ring_ptr) - 1}", WALL),
        (f"corners: {len(t.corners)}, reflex: {int(np.count_nonzero(t.corner_reflex))}", None),
    ]


STYLES = ("full", "plain")  # plain: the map and the paths only (no cells, pieces, legend)


def free_space_box(t: Topology, margin: float = 0.02) -> tuple[float, float, float, float]:
    """The free space's bounding box (x0, y0, x1, y1), grown by ``margin`` of its long side so
    that walls at its edge stay visible: ``render --crop`` on a large SLAM map."""
    lo, hi = t.corners.min(axis=0), t.corners.max(axis=0)
    pad = margin * float(max(hi - lo))
    return float(lo[0] - pad), float(lo[1] - pad), float(hi[0] + pad), float(hi[1] + pad)


def topology_canvas(
    topology: Topology,
    *,
    occupied: np.ndarray | None = None,
    raster_shape: tuple[int, int] | None = None,
    max_size: int = 2000,
    window: Sequence[float] | None = None,
    style: str = "full",
    north_up: bool = False,
) -> MapCanvas:
    """The base picture without legend: background, cells, walls and cutlines.

    The topology is in its local frame: a raster's pixel frame, so ``occupied`` (that raster)
    or ``raster_shape`` set the picture's area; without either the bounds are fitted to it.
    ``window`` (x0, y0, x1, y1, local frame) shows that box only (drawn from the polygons, not
    the raster); ``style="plain"`` leaves out the cells and cutlines; ``north_up`` draws local
    y upward (``is_north_up``).
    """
    if window is not None and occupied is not None:
        raise ValueError("a window is drawn from the polygons, not from a raster")
    shape = np.shape(occupied)[:2] if occupied is not None else raster_shape
    if window is not None:
        shape = None
    canvas = MapCanvas.fit(
        topology.bounds if window is None else window,
        raster_shape=tuple(shape) if shape else None,
        max_size=max_size,
        north_up=north_up,
    )
    if occupied is None:
        draw_free_space(canvas, topology)
    else:
        draw_occupancy(canvas, occupied)
    if style != "plain":
        draw_cells(canvas, topology)
    draw_walls(canvas, topology)
    if style != "plain":
        draw_cutlines(canvas, topology)
    return canvas


def render_topology(
    topology: Topology,
    *,
    occupied: np.ndarray | None = None,
    raster_shape: tuple[int, int] | None = None,
    max_size: int = 2000,
    window: Sequence[float] | None = None,
    style: str = "full",
    north_up: bool = False,
    scale_bar: tuple[float, str] | None = None,
) -> np.ndarray:
    """BGR uint8 picture of the topology with a legend strip below the map area (none when
    ``style="plain"``); ``scale_bar`` (map units a local unit, their name) adds one below."""
    canvas = topology_canvas(
        topology,
        occupied=occupied,
        raster_shape=raster_shape,
        max_size=max_size,
        window=window,
        style=style,
        north_up=north_up,
    )
    image = canvas.image
    if scale_bar is not None:
        image = add_scale_bar(image, scale_bar[0] / canvas.scale, scale_bar[1])
    if style == "plain":
        return image
    return add_legend(image, topology_legend(topology))


def plan_canvas(
    init: Init,
    *,
    size: int | None = None,
    max_size: int = 2000,
    window: Sequence[float] | None = None,
) -> MapCanvas:
    """A blank canvas over the init's map (in its local frame): ``window`` (x0, y0, x1, y1)
    when given, else its raster when it was built from one, else its bounds; ``size`` fixes
    the long side (e.g. the raster times a scale)."""
    m = init.map
    shape = m.meta.get("raster_shape") if window is None else None
    low = min(600, max_size) if size is None else size
    return MapCanvas.fit(
        m.topology.bounds if window is None else window,
        raster_shape=tuple(shape) if shape else None,
        max_size=max_size if size is None else size,
        min_size=low,
        north_up=is_north_up(m.frame),
    )


def with_scale_bar(canvas: MapCanvas, m) -> np.ndarray:
    """The canvas's picture with a scale bar below it for a map in a world frame (a raster in
    its pixel frame needs none)."""
    if m.frame.name == "pixel":
        return canvas.image
    return add_scale_bar(canvas.image, m.unit / canvas.scale, m.units)


def is_north_up(frame) -> bool:
    """Whether a map's local y points up in its own frame (a GeoJSON map): then pictures mirror
    rows so that north is at the top. A ROS map's local frame is its image, already north up."""
    return frame.name != "pixel" and frame.scale[1] > 0


def _start_text(init: Init) -> str:
    """The legend's start entry: the start, or the sources of a several-start init."""
    starts = init.starts
    if len(starts) == 1:
        return f"start {point_text(init.start)}"
    shown = ", ".join(point_text(p) for p in starts[:3].tolist())
    return f"{len(starts)} sources {shown}{', ...' if len(starts) > 3 else ''}"


def render_plan(
    init: Init,
    *,
    goals: Sequence[GoalResult] = (),
    distance: bool = False,
    max_size: int = 2000,
    window: Sequence[float] | None = None,
    style: str = "full",
) -> np.ndarray:
    """The map's dissection with a start's plan: encoding-set pieces coloured by root, the
    optimal paths to ``goals``, optionally the exact distance heatmap under the dissection,
    a legend and (with the heatmap) a colour bar below. ``window``: show that box only (see
    ``plan_canvas``); ``style="plain"``: the map, the heatmap if asked, the start and the
    paths, without cells, cutlines, pieces or legend."""
    t = init.map.topology
    plain = style == "plain"
    canvas = plan_canvas(init, max_size=max_size, window=window)
    draw_free_space(canvas, t)
    bar, unreached = None, False
    entries = topology_legend(t, tinted=not distance)
    if distance:
        field = canvas_field(canvas, init)
        bar = draw_distance(canvas, field)
        unreached = unreached_free(canvas, init, field)
    elif not plain:
        draw_cells(canvas, t)
    draw_walls(canvas, t)
    if not plain:
        draw_cutlines(canvas, t)
        # thin pieces over a heatmap, so that the colours underneath stay readable
        n_roots = draw_pieces(canvas, t, init, thickness=1 if distance else None)
    draw_paths(canvas, goals, init.map.to_local)
    for start in init._local_starts():
        draw_start(canvas, start)
    image = with_scale_bar(canvas, init.map)
    if plain:
        return image if bar is None else add_colour_bar(image, *bar, init.map.units)
    entries += [
        (_start_text(init), START),
        (f"encoding-set pieces: {len(init.arrays['piece_root'])} from {n_roots} roots", None),
    ]
    for r in goals[:6]:
        what = f"length {r.length:.6g}" if r.reachable else "unreachable"
        entries.append((f"goal {point_text(r.goal)}: {what}", GOAL))
    if len(goals) > 6:
        entries.append((f"... and {len(goals) - 6} more goals", None))
    if unreached:
        entries.append(("free, not reachable", FREE))
    image = add_legend(image, entries)
    if bar is not None:
        image = add_colour_bar(image, *bar, init.map.units)
    return image


def render_distance_field(init: Init, *, scale: float = 1.0, grid=None) -> np.ndarray:
    """A heatmap of the exact distance field for people: viridis, iso-distance lines at a
    round interval, obstacles dark, unreachable free space light, the start marked, a colour
    bar with units. The picture is the raster times ``scale`` (at least 600 pixels across),
    or the cells of ``grid`` (a vector map's ``map_grid``: the same grid and values as its
    .npy and GeoTIFF), each drawn as k x k pixels, k the least that makes 600 across."""
    from cdt_cli.planning.field import distance_on_grid

    m = init.map
    shape = m.meta.get("raster_shape")
    if grid is not None:  # each cell k x k picture pixels, k enough to be readable
        k = max(1, -(-600 // max(grid.shape)))
        image = np.full((grid.shape[0] * k, grid.shape[1] * k, 3), OBSTACLE, np.uint8)
        canvas = MapCanvas(image, k / grid.step, grid.origin, grid.north_up)
    elif shape:
        canvas = plan_canvas(init, size=max(600, round(max(shape) * scale)))
    else:
        box = np.asarray(m.topology.bounds, np.float64).reshape(2, 2)
        canvas = plan_canvas(init, size=max(600, round(float(np.ptp(box, axis=0).max()) * scale)))
    draw_free_space(canvas, m.topology)
    if grid is None:
        field = canvas_field(canvas, init)
    else:
        field = np.kron(distance_on_grid(init, grid), np.ones((k, k)))
    bar = draw_distance(canvas, field)
    draw_walls(canvas, m.topology)
    for start in init._local_starts():
        draw_start(canvas, start)
    entries = [(_start_text(init), START), ("obstacle", OBSTACLE)]
    if unreached_free(canvas, init, field):
        entries.append(("free, not reachable from the start", FREE))
    image = add_legend(with_scale_bar(canvas, m), entries)
    return add_colour_bar(image, *bar, m.units)


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Encode ``image`` (uint8 gray, BGR or BGRA) as PNG and write it atomically."""
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or image.size == 0:
        raise ValueError(
            f"write_png needs a non-empty uint8 image, got {image.dtype} {image.shape}"
        )
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"cannot encode an image of shape {image.shape} as PNG")
    atomic_write_bytes(path, buf.tobytes())
