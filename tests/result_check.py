"""Comparing answers bit for bit: goals drawn where answers go wrong (corners, cutlines, cell
edges, around the map), given as callers give them, and ``GoalResult``s compared field by
field, array bytes, shared arrays, repr and JSON. For the compiled cases of ``Init.get_goal``
and ``Map.path`` against their checked Python paths."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st
from strategies import free_points

from cdt_cli.api import Map
from cdt_cli.errors import CdtError
from cdt_cli.geometry.frame import Frame
from cdt_cli.planning.result import GoalResult

FRAMES = [
    Frame.identity("geojson"),  # the path is the local path itself
    Frame("geojson", (-3.5, 7.0), (2.0**-3, 2.0**-3)),  # exact: a power of two, a short shift
    Frame("world", (12.3, 45.6), (0.05, -0.05)),  # a ROS map's y flip, every conversion rounds
]


@st.composite
def goal_points(draw: st.DrawFn, m: Map, polys) -> tuple[float, float]:
    """A local-frame point: in the free space, a corner, on a cutline or a cell's edge, or
    anywhere around the map (in obstacles, outside it)."""
    t = m.topology
    kind = draw(st.sampled_from(["free", "corner", "cutline", "cell edge", "around"]))
    if kind == "free":
        return draw(free_points(polys))
    if kind == "corner":
        return tuple(t.corners[draw(st.integers(0, len(t.corners) - 1))].tolist())
    if kind == "around":
        x0, y0, x1, y1 = t.bounds
        w, h = x1 - x0, y1 - y0
        return draw(st.floats(x0 - w / 4, x1 + w / 4)), draw(st.floats(y0 - h / 4, y1 + h / 4))
    if kind == "cutline" and len(t.cutlines):
        a, b = t.corners[t.cutlines[draw(st.integers(0, len(t.cutlines) - 1))]]
    else:
        cell = t.cell_polygon(draw(st.integers(0, t.n_cells - 1)))
        i = draw(st.integers(0, len(cell) - 1))
        a, b = cell[i], cell[(i + 1) % len(cell)]
    f = (
        draw(st.sampled_from([0.0, 0.25, 0.5, 1.0]))
        if draw(st.booleans())
        else draw(st.floats(0, 1))
    )
    return tuple((a + f * (b - a)).tolist())


def as_given(draw: st.DrawFn, x: float, y: float):
    """The goal the way a caller may pass it: tuple or list of floats, numpy floats, ints, an
    array, or something that is not two numbers."""
    kind = draw(st.sampled_from(["tuple", "tuple", "list", "numpy", "int", "array", "bad"]))
    if kind == "list":
        return [x, y]
    if kind == "numpy":
        return np.float64(x), np.float64(y)
    if kind == "int" and math.isfinite(x) and math.isfinite(y):
        return round(x), round(y)
    if kind == "array":
        return np.array([x, y])
    if kind == "bad":
        return draw(st.sampled_from([(x,), (x, y, 0.0), (str(x), y), (True, y), (10**400, y)]))
    return x, y


def same(a: GoalResult, b: GoalResult) -> None:
    """Equal bit for bit: every field, the arrays' bytes, which arrays are shared, repr, JSON."""
    assert type(a) is type(b) is GoalResult
    assert a.goal == b.goal and [type(v) for v in a.goal] == [float, float]
    assert (a.reachable, a.error, a.snapped_from, a.turns) == (
        b.reachable,
        b.error,
        b.snapped_from,
        b.turns,
    )
    assert a.length == b.length or (math.isnan(a.length) and math.isnan(b.length))
    for p, q in ((a.path, b.path), (a.local_path, b.local_path)):
        assert (p is None) == (q is None)
        if p is not None:
            assert p.dtype == q.dtype and p.shape == q.shape and p.tobytes() == q.tobytes()
    assert (a.path is a.local_path) == (b.path is b.local_path)
    assert repr(a) == repr(b)
    if a.path is None or np.isfinite(a.path).all():
        assert a.to_json() == b.to_json()


def outcome(fn, *points, snap: bool):
    """fn's result for ``points``, or the type and message of the error it raised."""
    try:
        return fn(*points, snap=snap)
    except (CdtError, OverflowError) as e:
        return type(e), str(e)
