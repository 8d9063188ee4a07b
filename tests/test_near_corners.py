"""Starts a hair from a corner of the free space answer as the corner does.

Lengths are continuous in the start: from a point ``eps`` away from corner c, every goal is at
most ``eps`` nearer or farther than from c. A start 1e-200 beside a corner squares its
distance to a cutline's end to zero, and one a rounding error beside a cutline sees almost half
a turn through it with a cross product of no reliable sign: both once lost the cones they see
through and answered too long (55.14 for 51.03). Independent of the oracle, whose own
floating-point predicates cannot place such points."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import free_points, polygon_maps

from cdt_cli.api import Map
from cdt_cli.geometry.frame import Frame
from cdt_cli.mesh.dissection import dissect


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_a_start_a_hair_from_a_corner_answers_as_the_corner(data):
    polys, bounds = data.draw(polygon_maps())
    m = Map(topology=dissect(polys, bounds), frame=Frame.identity("geojson"))
    corners = m.topology.corners
    c = corners[data.draw(st.integers(0, len(corners) - 1))]
    if (corners == c).all(axis=1).sum() > 1:
        return  # a pinch: the hair may lie in the other wedge, where lengths jump
    eps = 10.0 ** -data.draw(st.sampled_from([200, 100, 30, 15, 9]))
    angle = data.draw(st.floats(0, 2 * np.pi))
    s = (float(c[0] + eps * np.cos(angle)), float(c[1] + eps * np.sin(angle)))
    if m.locate([s])[0] < 0:
        return  # the hair points into the obstacle
    goals = np.array([data.draw(free_points(polys)) for _ in range(6)])
    at_corner = m.set_init((float(c[0]), float(c[1]))).distances(goals)
    beside = m.set_init(s).distances(goals)
    step = float(np.hypot(s[0] - c[0], s[1] - c[1]))
    for g, a, b in zip(goals, at_corner, beside, strict=True):
        if np.isinf(a) or np.isinf(b):
            continue  # the hair is in a pocket the corner's cells do not reach
        assert abs(a - b) <= step + 1e-12 * max(1.0, a), (tuple(c), s, tuple(g), a, b)
