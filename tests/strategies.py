"""Hypothesis strategies for free-space maps, occupancy grids and points in free space.

The obstacles of polygon maps are drawn with coordinates that are small multiples of 1/4, so
touching and corner-touching obstacles touch exactly and points on edges are exactly on them;
where drawn obstacles overlap, their union has vertices at the edges' crossings, which are
rounded and need not be multiples of 1/4 (tests that move a map exactly put it on a grid
first, see test_frames.py).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import strategies as st
from shapely import Polygon

Bounds = tuple[float, float, float, float]
_Q = 4  # coordinates are multiples of 1 / _Q


def _q(v: float) -> float:
    return round(v * _Q) / _Q


@st.composite
def _star(draw: st.DrawFn, cx: float, cy: float, size: float) -> Polygon:
    """A random star-shaped polygon around (cx, cy) (triangles when it draws 3 vertices)."""
    n = draw(st.integers(3, 8))
    angles = sorted(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n)))
    radii = draw(st.lists(st.floats(0.25 * size, size), min_size=n, max_size=n))
    pts = [
        (_q(cx + r * math.cos(a)), _q(cy + r * math.sin(a)))
        for a, r in zip(angles, radii, strict=True)
    ]
    poly = shapely.make_valid(Polygon(pts))
    parts = [p for p in shapely.get_parts(poly) if isinstance(p, Polygon) and p.area > 0]
    return max(parts, key=lambda p: p.area) if parts else shapely.box(cx, cy, cx + 1, cy + 1)


@st.composite
def _obstacle(draw: st.DrawFn, width: float, height: float, others: list[Polygon]) -> Polygon:
    """A box, triangle or star; sometimes placed to touch another obstacle at a corner or edge."""
    kind = draw(st.sampled_from(["box", "star", "corner", "edge"]))
    if others and kind in ("corner", "edge"):
        base = draw(st.sampled_from(others))
        x0, y0, x1, y1 = base.bounds
        w, h = (_q(draw(st.floats(0.5, width / 4))) for _ in range(2))
        if kind == "corner":  # shares exactly the bounding-box corner of a box obstacle
            return shapely.box(x1, y1, x1 + w, y1 + h)
        return shapely.box(x1, y0, x1 + w, y0 + h)
    cx = _q(draw(st.floats(1, width - 1)))
    cy = _q(draw(st.floats(1, height - 1)))
    size = _q(draw(st.floats(0.5, min(width, height) / 4)))
    if kind == "box":
        return shapely.box(cx - size, cy - size / 2, cx + size, cy + size / 2)
    return draw(_star(cx, cy, size))


@st.composite
def polygon_maps(draw: st.DrawFn, max_obstacles: int = 6) -> tuple[list[Polygon], Bounds]:
    """(free polygons, bounds): a rectangle minus random obstacles that may be disjoint,
    overlap, share edges or touch at a corner (free space then pinches there)."""
    width = float(draw(st.integers(8, 40)))
    height = float(draw(st.integers(8, 40)))
    obstacles: list[Polygon] = []
    for _ in range(draw(st.integers(0, max_obstacles))):
        boxes = [o for o in obstacles if len(o.exterior.coords) == 5]
        obstacles.append(draw(_obstacle(width, height, boxes)))
    world = shapely.box(0, 0, width, height)
    free = shapely.difference(world, shapely.union_all(obstacles)) if obstacles else world
    polys = [p for p in shapely.get_parts(free) if isinstance(p, Polygon) and p.area > 0]
    return polys, (0.0, 0.0, width, height)


@st.composite
def free_points(draw: st.DrawFn, polygons: list[Polygon]) -> tuple[float, float]:
    """A point in the closed free space: inside, on an edge, or exactly on a vertex."""
    poly = draw(st.sampled_from(polygons))
    rings = [np.asarray(r.coords)[:-1] for r in (poly.exterior, *poly.interiors)]
    ring = draw(st.sampled_from(rings))
    i = draw(st.integers(0, len(ring) - 1))
    a, b = ring[i], ring[(i + 1) % len(ring)]
    where = draw(st.sampled_from(["inside", "inside", "edge", "vertex"]))
    if where == "vertex":
        return float(a[0]), float(a[1])
    if where == "edge":
        # a + f (b - a) rounds off the edge, to either side: keep it only where GEOS's robust
        # predicate says it is in the closed free space (the product decides exactly too)
        f = draw(st.integers(1, 7)) / 8
        p = float(a[0] + f * (b[0] - a[0])), float(a[1] + f * (b[1] - a[1]))
        return p if poly.covers(shapely.Point(p)) else (float(a[0]), float(a[1]))
    x0, y0, x1, y1 = poly.bounds
    for _ in range(20):
        # no subnormals: the oracle's floating-point predicates underflow there
        p = (
            draw(st.floats(x0, x1, allow_subnormal=False)),
            draw(st.floats(y0, y1, allow_subnormal=False)),
        )
        if poly.covers(shapely.Point(p)):
            return p
    q = poly.representative_point()
    return q.x, q.y


@st.composite
def cutline_points(draw: st.DrawFn, topo) -> tuple[float, float]:
    """A point of one of ``topo``'s cutlines: a + f (b - a) rounds exactly onto the segment or
    a hair to either side of it (a start beside a cutline sees almost half a turn through it)."""
    a, b = topo.corners[topo.cutlines[draw(st.integers(0, len(topo.cutlines) - 1))]]
    f = draw(st.sampled_from([1 / 2, 1 / 8, 1 / 3, 1 / 1000, 999 / 1000, 2.0**-20, 1 - 2.0**-20]))
    return float(a[0] + f * (b[0] - a[0])), float(a[1] + f * (b[1] - a[1]))


@st.composite
def occupancy_grids(draw: st.DrawFn, max_side: int = 24) -> np.ndarray:
    """Random bool masks (True = blocked): speckle, diagonal touches, 1-pixel corridors."""
    h, w = draw(st.integers(1, max_side)), draw(st.integers(1, max_side))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kind = draw(st.sampled_from(["speckle", "diagonal", "corridors", "mixed"]))
    grid = rng.random((h, w)) < draw(st.floats(0.0, 0.5))
    if kind in ("diagonal", "mixed"):  # checkerboard patches: blocked pixels touching at corners
        r0, c0 = rng.integers(0, h), rng.integers(0, w)
        rr, cc = np.mgrid[0:h, 0:w]
        patch = (abs(rr - r0) < h // 2 + 1) & (abs(cc - c0) < w // 2 + 1)
        grid = np.where(patch, (rr + cc) % 2 == 0, grid)
    if kind in ("corridors", "mixed"):  # walls every other row/column with 1-pixel gaps
        walls = np.zeros((h, w), bool)
        if rng.random() < 0.5:
            walls[1::2, :] = True
            for r in range(1, h, 2):
                walls[r, rng.integers(0, w)] = False
        else:
            walls[:, 1::2] = True
            for c in range(1, w, 2):
                walls[rng.integers(0, h), c] = False
        grid = walls if kind == "corridors" else grid | walls
    return grid


@st.composite
def fan_maps(draw: st.DrawFn) -> tuple[list[Polygon], Bounds]:
    """(free polygons, bounds): a rectangle minus 1-3 many-sided obstacles whose vertices
    fan out to far corners: round ones (regular or jittered n-gons), stars (alternating radii)
    and combs (teeth of random lengths on a bar); they may overlap or touch the domain's edge."""
    width = float(draw(st.integers(20, 60)))
    height = float(draw(st.integers(20, 60)))
    obstacles: list[Polygon] = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["circle", "jittered", "star", "comb"]))
        n = draw(st.integers(12, 64))
        cx, cy = draw(st.floats(4, width - 4)), draw(st.floats(4, height - 4))
        r = draw(st.floats(1.5, min(width, height) / 3))
        if kind == "comb":
            teeth = n // 2
            xs = cx - r + 2 * r * np.arange(teeth + 1) / teeth
            tips = [draw(st.floats(0.2, 1.0)) * r for _ in range(teeth)]
            pts = [(xs[0], cy - r / 4)]
            for k in range(teeth):
                mid = (xs[k] + xs[k + 1]) / 2
                pts += [(xs[k], cy + tips[k]), (mid, cy + tips[k]), (mid, cy), (xs[k + 1], cy)]
            pts.append((xs[-1], cy - r / 4))
        else:
            t = np.arange(n) * 2 * math.pi / n
            if kind == "star":
                rad = np.where(np.arange(n) % 2 == 0, r, r * draw(st.floats(0.3, 0.9)))
            elif kind == "jittered":
                rad = r * (
                    1 + 0.05 * np.asarray(draw(st.lists(st.floats(-1, 1), min_size=n, max_size=n)))
                )
            else:
                rad = np.full(n, r)
            pts = list(
                zip((cx + rad * np.cos(t)).tolist(), (cy + rad * np.sin(t)).tolist(), strict=True)
            )
        obstacles.append(shapely.make_valid(Polygon(pts)))
    world = shapely.box(0, 0, width, height)
    free = shapely.difference(world, shapely.union_all(obstacles))
    polys = [p for p in shapely.get_parts(free) if isinstance(p, Polygon) and p.area > 0]
    return polys, (0.0, 0.0, width, height)
