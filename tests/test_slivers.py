"""Obstacles thinner than rounding at the map's scale: a path goes around a sliver, never
through it, decided by the exact in-cone test of the propagation (planning/_setinit.pyx).
Expected answers come from the input's rational coordinates (``exact_check``): the shortest
path around one convex obstacle in an empty box wraps one of its two ends."""

from __future__ import annotations

import json
import math

import pytest
import shapely
from exact_check import rings_of, segment_free

import cdt_cli


def sliver_map(tmp_path, thickness: float):
    sliver = [(10.0, 50.0), (95.0, 50.0 + thickness), (95.0, 50.0 + 2 * thickness),
              (10.0, 50.0 + thickness)]  # fmt: skip
    box = [(0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)]
    feats = [
        {"type": "Feature", "properties": {"role": role},
         "geometry": {"type": "Polygon", "coordinates": [[*map(list, ring), list(ring[0])]]}}
        for role, ring in (("boundary", box), ("obstacle", sliver))
    ]  # fmt: skip
    path = tmp_path / "sliver.geojson"
    path.write_text(json.dumps({"type": "FeatureCollection", "features": feats}))
    return cdt_cli.build_map(path), [rings_of(shapely.Polygon(box, [sliver]))], sliver


def length(path) -> float:
    return math.fsum(math.dist(p, q) for p, q in zip(path, path[1:], strict=False))


@pytest.mark.parametrize("thickness", [1e-12, 1e-13, 2.0**-45, 2.0**-47])
def test_a_path_goes_around_a_sliver(tmp_path, thickness):
    """The issue's sliver (10,50),(95,50+t),(95,50+2t),(10,50+t) in [0,100]^2, from (50,40)
    to (50,60): it must wrap the sliver's left or right end, down to one ulp of 50 thick."""
    m, exact, s = sliver_map(tmp_path, thickness)
    start, goal = (50.0, 40.0), (50.0, 60.0)
    assert not segment_free(exact, start, goal)
    detours = [[start, s[0], s[3], goal], [start, s[1], s[2], goal]]
    assert all(segment_free(exact, p, q) for d in detours for p, q in zip(d, d[1:], strict=False))
    want = min(length(d) for d in detours)
    r = m.set_init(start).get_goal(goal)
    pts = [tuple(p) for p in r.path.tolist()]
    assert all(segment_free(exact, p, q) for p, q in zip(pts, pts[1:], strict=False)), pts
    assert r.length == pytest.approx(want, rel=1e-14)
