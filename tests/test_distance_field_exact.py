"""The distance field is GetGoal itself: every pixel centre's value equals ``get_goal`` and
``distances`` at that point bit for bit, centres on cutlines and corners included (they belong
to several cells, and GetGoal takes the minimum over all of them)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdt_cli.api import build_map
from cdt_cli.errors import CdtError
from cdt_cli.planning.field import Grid, distance_field, distance_on_grid, grid_centres, map_grid

MAPS = Path(__file__).resolve().parents[1] / "maps"
BUNDLED = {
    "cluttered": (MAPS / "cluttered.png", (500.0, 500.0)),
    "trap": (MAPS / "trap.png", (500.0, 500.0)),
    "maze": (MAPS / "maze.png", (50.0, 50.0)),
    "depot (world frame)": (MAPS / "real" / "nav2_depot" / "depot.yaml", None),
}
# scale 0.5 puts grid centres on odd pixel corners, so many lie exactly on cutlines and corners
SCALES = (1.0, 0.5)


def _boundary_centres(m, scale: float) -> np.ndarray:
    """(row, col) of grid centres that lie in two or more cells: the grid centres nearest to
    every corner and to points along every cell edge, kept where the exact point location
    finds several cells."""
    t, loc = m.topology, m.locator
    grid = map_grid(m, scale=scale)
    xs, ys = grid_centres(grid)
    e = loc.edge_xy
    s = np.linspace(0.0, 1.0, 33)[:, None]
    pts = np.vstack([t.corners, *(e[:, :2] + k * (e[:, 2:] - e[:, :2]) for k in s)])
    cols = np.clip(np.rint((pts[:, 0] - grid.origin[0]) / grid.step - 0.5), 0, len(xs) - 1)
    rows = np.clip(np.rint((pts[:, 1] - grid.origin[1]) / grid.step - 0.5), 0, len(ys) - 1)
    rc = np.unique(np.column_stack([rows, cols]).astype(np.int64), axis=0)
    many = [len(loc.locate_one(xs[c], ys[r])) >= 2 for r, c in rc.tolist()]
    return rc[np.array(many, bool)]


def _assert_field_is_get_goal(init, field, rows, cols, scale: float) -> None:
    """``field[rows, cols]`` equals ``distances`` at those centres (map frame) exactly, and
    ``get_goal`` at a few hundred of them; centres whose map-frame coordinates do not round-trip
    to the same local point are not the same goal, so they are left out."""
    m = init.map
    xs, ys = grid_centres(map_grid(m, scale=scale))
    local = np.column_stack([xs[cols], ys[rows]])
    user = m.to_user(local)
    same = (m.to_local(user) == local).all(axis=1)
    assert same.mean() > 0.5
    rows, cols, user = rows[same], cols[same], user[same]
    got = field[rows, cols]
    assert np.array_equal(got, init.distances(user))
    few = np.linspace(0, len(user) - 1, min(len(user), 300)).astype(int)
    ref = np.array([init.get_goal(p).length for p in user[few]])
    assert np.array_equal(got[few], ref)


@pytest.fixture(scope="module", params=list(BUNDLED), ids=list(BUNDLED))
def init(request):
    path, start = BUNDLED[request.param]
    m = build_map(path)
    if start is None:  # the centre of the largest cell: free in any frame
        t = m.topology
        areas = [abs(_area(t.cell_polygon(i))) for i in range(t.n_cells)]
        start = tuple(m.to_user(t.cell_polygon(int(np.argmax(areas))).mean(axis=0)).tolist())
    return m.set_init(start)


def _area(xy: np.ndarray) -> float:
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.mark.parametrize("scale", SCALES)
def test_bundled_field_equals_get_goal_bit_for_bit(init, scale: float) -> None:
    field = distance_field(init, scale=scale, dtype=np.float64)
    rng = np.random.default_rng(5)
    edge = _boundary_centres(init.map, scale)
    assert len(edge) >= 10  # the test does reach centres on cutlines and corners
    reached = np.argwhere(np.isfinite(field))
    pick = reached[rng.integers(0, len(reached), 20000)]
    anywhere = np.column_stack([rng.integers(0, n, 5000) for n in field.shape])
    rc = np.vstack([edge, pick, anywhere])
    _assert_field_is_get_goal(init, field, rc[:, 0], rc[:, 1], scale)
    assert np.isfinite(field[edge[:, 0], edge[:, 1]]).any()


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    simplify=st.sampled_from([0.0, 1.0]),
    scale=st.sampled_from(SCALES + (1.5,)),
)
def test_random_maps_every_centre_equals_get_goal(seed: int, simplify: float, scale: float) -> None:
    rng = np.random.default_rng(seed)
    img = np.full((40, 56), 255, np.uint8)
    for _ in range(rng.integers(1, 8)):
        x, y = rng.integers(0, 52), rng.integers(0, 36)
        img[y : y + rng.integers(1, 12), x : x + rng.integers(1, 12)] = 0
    free = np.argwhere(img > 0)
    r, c = free[rng.integers(len(free))]
    path = Path(f"/tmp/cdt-field-exact-{seed}.png")
    cv2.imwrite(str(path), img)
    try:
        init = build_map(path, simplify=simplify).set_init((c + 0.5, r + 0.5))
    except CdtError:
        return  # e.g. the start pixel was cut off by the conservative simplification
    field = distance_field(init, scale=scale, dtype=np.float64)
    rows, cols = np.indices(field.shape).reshape(2, -1)
    _assert_field_is_get_goal(init, field, rows, cols, scale)


def test_any_grid_equals_get_goal_and_is_inf_off_the_map(tmp_path: Path) -> None:
    """A grid that overhangs the map (negative origin, odd step), and one beside it."""
    img = np.full((40, 60), 255, np.uint8)
    img[10:30, 20:24] = 0
    img[5:9, 40:52] = 0
    cv2.imwrite(str(tmp_path / "m.png"), img)
    init = build_map(tmp_path / "m.png").set_init((5.5, 20.5))
    over = Grid((-10.25, -7.5), 0.75, (80, 110))
    field = distance_on_grid(init, over, dtype=np.float64)
    xs, ys = grid_centres(over)
    pts = np.column_stack([np.tile(xs, len(ys)), np.repeat(ys, len(xs))])
    assert np.array_equal(field.ravel(), init.distances(pts))
    assert np.isinf(field).any() and np.isfinite(field).any()
    beside = distance_on_grid(init, Grid((100.0, 0.0), 1.0, (10, 10)))
    assert beside.dtype == np.float32 and np.isinf(beside).all()
