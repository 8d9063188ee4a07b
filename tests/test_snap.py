"""Map.snap: any point comes back free, at the free space's nearest point (moved inward by the
least that keeps it free), on random polygon maps and on the bundled raster."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import polygon_maps

import cdt_cli
from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.mesh.dissection import dissect

ROOT = Path(__file__).resolve().parents[1]


def check_snap(m: Map, free, point: tuple[float, float]) -> None:
    q = m.snap(point)
    assert m.locate([q])[0] >= 0, f"snap({point}) = {q} is not free"
    want = shapely.distance(free, shapely.Point(point))
    got = float(np.hypot(q[0] - point[0], q[1] - point[1]))
    # the nearest point, moved inward by a rounding error's worth (a power of two of the way
    # to its cell's centre: at most 2^-k of the cell's size for the first k that is free)
    assert got <= want + 1e-6 * max(1.0, want), (point, q, got, want)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_random_maps_snap_every_point_to_the_nearest_free_point(data):
    polys, bounds = data.draw(polygon_maps())
    m = Map(topology=dissect(polys, bounds), frame=Frame.identity("geojson"))
    free = shapely.union_all(polys)
    x0, y0, x1, y1 = bounds
    for _ in range(5):
        p = (data.draw(st.floats(x0 - 3, x1 + 3)), data.draw(st.floats(y0 - 3, y1 + 3)))
        check_snap(m, free, p)


def test_points_deep_in_the_obstacles_of_a_raster_map_snap_free():
    # on maps/cluttered.png the nearest wall point of (900, 870) rounded to the obstacle's side,
    # where no cell holds it, and snap gave up ("no free point found")
    m = cdt_cli.build_map(ROOT / "maps" / "cluttered.png")
    t = m.topology
    free = shapely.union_all([shapely.Polygon(t.cell_polygon(i)) for i in range(t.n_cells)]).buffer(
        0
    )
    rng = np.random.default_rng(0)
    pts = [(900.0, 870.0)] + [tuple(p) for p in rng.uniform(0, 1000, (300, 2))]
    blocked = [p for p in pts if m.locate([p])[0] < 0]
    assert len(blocked) > 30
    for p in blocked:
        check_snap(m, free, p)
