"""``Init.get_goal``'s compiled common case (``GoalTracer``) answers exactly as the checked path.

A goal of two numbers, in the free space and reached, is answered in one compiled call; every
other goal goes through ``Init._get_goal_checked`` (the point parsed, errors, snapping). On
random maps in several frames and goals on vertices, cutlines, cell edges, in obstacles,
outside the map and not finite, both give the same ``GoalResult`` bit for bit: fields, path
arrays, repr and JSON; ``Init.get_goals`` and ``Init.paths`` (the same goals as arrays)
give ``get_goal``'s lengths and paths, also on a map planned in a projection.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from result_check import FRAMES, as_given, goal_points, outcome, same
from strategies import free_points, polygon_maps

from cdt_cli.api import Map, Paths, build_map
from cdt_cli.mesh.dissection import dissect
from cdt_cli.planning.result import FOUND, GOAL_NOT_FREE, UNREACHABLE, GoalResult


def same_row(paths: Paths, i: int, want) -> None:
    """Row i of ``Init.paths`` is ``want``, ``get_goal``'s answer (or the error it raised for
    a goal that is not a finite point), bit for bit: status, length and path."""
    if not isinstance(want, GoalResult):  # not a finite point: not in the free space
        assert (paths.status[i], paths.length[i]) == (GOAL_NOT_FREE, math.inf)
        assert paths.path(i) is None and paths.path_ptr[i] == paths.path_ptr[i + 1]
        return
    status = FOUND if want.reachable else GOAL_NOT_FREE if want.error else UNREACHABLE
    assert (paths.status[i], paths.reachable[i]) == (status, want.reachable)
    assert paths.length[i] == want.length
    p = paths.path(i)
    if want.path is None:
        assert p is None and paths.path_ptr[i] == paths.path_ptr[i + 1]
    else:
        assert p.dtype == want.path.dtype and p.shape == want.path.shape
        assert p.tobytes() == want.path.tobytes()


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_compiled_get_goal_answers_as_the_checked_one(data):
    polys, bounds = data.draw(polygon_maps(max_obstacles=5))
    m = Map(topology=dissect(polys, bounds), frame=data.draw(st.sampled_from(FRAMES)))
    start = tuple(m.to_user(np.asarray(data.draw(free_points(polys)))).tolist())
    assume(m.locate([start])[0] >= 0)  # a start rounded out of the free space by the frame
    init = m.set_init(start)
    fast = init.tracer.answer
    assert fast(start) is not None  # the start is free and reached: answered compiled
    goals = [data.draw(goal_points(m, polys)) for _ in range(data.draw(st.integers(1, 12)))]
    goals += [(math.nan, 1.0), (math.inf, 0.0), (1e300, -1e300)]
    user = [tuple(float(v) for v in m.to_user(np.asarray(p, np.float64))) for p in goals]
    as_arrays = init.paths(np.asarray(user))
    for i, goal in enumerate(user):
        same_row(as_arrays, i, outcome(init.get_goal, goal, snap=False))
    for x, y in user:
        goal = as_given(data.draw, x, y)
        snap = data.draw(st.booleans())
        want = outcome(init._get_goal_checked, goal, snap=snap)
        got = outcome(init.get_goal, goal, snap=snap)
        if isinstance(want, GoalResult):
            same(got, want)
            if type(goal) is tuple and [type(v) for v in goal] == [float, float]:
                same(init.get_goals([goal], snap=snap)[0], want)  # the batch's tracing
            r = fast(goal)
            event("compiled" if r is not None else f"checked, reachable {want.reachable}")
            if r is not None:
                assert want.reachable and want.error is None
                same(r, want)
        else:
            assert got == want


LON0, LAT0, D = -8.62, 41.14, 0.01  # about 1 km in Porto


def _box(x0: float, y0: float, x1: float, y1: float) -> list[list[float]]:
    """A ring around (x0, y0)-(x1, y1), in units of D from (LON0, LAT0)."""
    xy = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
    return [[LON0 + D * x, LAT0 + D * y] for x, y in xy]


@pytest.mark.parametrize("crs", ["lonlat", "planar"])
def test_arrays_answer_as_get_goal_on_a_projected_map(crs, tmp_path):
    """On a lon/lat map (planned in a local projection, where ``get_goal`` has no compiled
    case) and on the same numbers read as plane coordinates: a box with two walls and an
    island that cannot be reached. ``Init.paths`` and ``Init.get_goals`` give ``get_goal``'s
    answer for every goal, bit for bit: found, unreachable (on the island) and not free (in
    a wall, outside, off the globe, not finite); ``distances`` and ``get_goals_arrays`` the
    same lengths."""
    free = [
        [_box(0, 0, 1, 1), _box(0.3, 0.1, 0.4, 0.8)[::-1], _box(0.6, 0.3, 0.9, 0.4)[::-1]],
        [_box(1.2, 0, 1.5, 0.3)],
    ]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "free"},
                "geometry": {"type": "Polygon", "coordinates": c},
            }
            for c in free
        ],
    }
    (tmp_path / "m.geojson").write_text(json.dumps(doc))
    m = build_map(tmp_path / "m.geojson", crs=crs)
    assert (m._projection is not None) == (crs == "lonlat")
    init = m.set_init((LON0 + 0.1 * D, LAT0 + 0.5 * D))
    rng = np.random.default_rng(5)
    goals = np.column_stack(
        [LON0 + D * rng.uniform(-0.1, 1.6, 300), LAT0 + D * rng.uniform(-0.1, 1.1, 300)]
    )
    goals = np.vstack(
        [goals, m.to_user(m.topology.corners), [[math.nan, LAT0], [1e300, 0.0], [0.0, 95.0]]]
    )
    as_arrays = init.paths(goals)
    batch = init.get_goals(goals)
    for i, goal in enumerate(map(tuple, goals.tolist())):
        want = outcome(init.get_goal, goal, snap=False)
        same_row(as_arrays, i, want)
        if isinstance(want, GoalResult):
            same(batch[i], want)
        else:
            assert not batch[i].reachable and "not a finite point" in batch[i].error
    assert set(as_arrays.status.tolist()) == {FOUND, UNREACHABLE, GOAL_NOT_FREE}
    assert as_arrays.length.tobytes() == init.distances(goals).tobytes()
    assert as_arrays.length.tobytes() == init.get_goals_arrays(goals)[0].tobytes()
    assert (init.tracer.answer(init.start) is None) == (crs == "lonlat")  # compiled: planar


def test_the_compiled_result_refuses_a_class_it_cannot_fill():
    """``GoalTracer`` fills ``GoalResult``'s slots itself: a result class whose ``__init__``
    does anything else (no slots, a ``__post_init__``, another number of fields) is refused
    when the tracer is made, not answered wrong."""
    from dataclasses import dataclass, fields, make_dataclass

    from cdt_cli.planning._getgoal import slot_offsets

    names = [(f.name, object) for f in fields(GoalResult)]
    assert sorted(slot_offsets(GoalResult)) == sorted(set(slot_offsets(GoalResult)))
    refused = [
        make_dataclass("NoSlots", names),
        make_dataclass("Six", names[:6], slots=True),
        dataclass(slots=True)(
            type("Post", (), {"__annotations__": dict(names), "__post_init__": lambda s: None})
        ),
    ]
    for cls in refused:
        with pytest.raises(TypeError):
            slot_offsets(cls)
