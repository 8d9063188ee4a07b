"""The orientation test against rational arithmetic (``fractions.Fraction``) on inputs built to
defeat floating point: points within a few ulps of a line, lines of every slope and magnitude,
coordinates far apart in magnitude. Both entry points run the compiled test
(``geometry/_predicates.pxd`` through ``geometry/_orient.pyx``): one point, and numpy arrays;
the Python integer fallback is checked on its own."""

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cdt_cli.geometry.predicates import orient_exact, orient_sign, orient_signs


def rational_sign(ax, ay, bx, by, px, py) -> int:
    ax, ay, bx, by, px, py = map(Fraction, (ax, ay, bx, by, px, py))
    det = (ax - px) * (by - py) - (ay - py) * (bx - px)
    return (det > 0) - (det < 0)


def nudge(v: float, k: int) -> float:
    """v moved k ulps (either way)."""
    for _ in range(abs(k)):
        v = float(np.nextafter(v, np.inf if k > 0 else -np.inf))
    return v


magnitudes = st.sampled_from([1e-300, 1e-150, 1e-20, 1e-6, 1.0, 3.0, 1e3, 5e6, 1e20, 1e100])
unit = st.floats(-1.0, 1.0, allow_nan=False)


@st.composite
def near_collinear(draw):
    """a, b and a point p on the rounded line through them, a few ulps off in x and y."""
    m = draw(magnitudes)
    ax, ay, bx, by = (draw(unit) * m for _ in range(4))
    off = draw(st.sampled_from([0.0, draw(unit) * m]))  # lines through the origin, or not
    ax, bx = ax + off, bx + off
    t = draw(st.floats(-2.0, 3.0, allow_nan=False))
    px = nudge(ax + t * (bx - ax), draw(st.integers(-3, 3)))
    py = nudge(ay + t * (by - ay), draw(st.integers(-3, 3)))
    return ax, ay, bx, by, px, py


@settings(max_examples=3000, deadline=None)
@given(near_collinear())
def test_one_point_matches_rationals(v) -> None:
    assert orient_sign(*v) == rational_sign(*v)
    assert orient_exact(*v) == rational_sign(*v)


@settings(max_examples=200, deadline=None)
@given(st.lists(near_collinear(), min_size=1, max_size=40))
def test_arrays_match_rationals(rows) -> None:
    cols = [np.array(c) for c in zip(*rows, strict=True)]
    got = orient_signs(*cols)
    assert got.dtype == np.int8
    assert got.tolist() == [rational_sign(*r) for r in rows]


def test_grid_of_ulps_around_a_line() -> None:
    """Shewchuk's picture: a 64 x 64 grid of ulp steps at (0.5, 0.5) against the line from
    (12, 12) to (24, 24); floats alone get most of these wrong."""
    x0 = np.array([nudge(0.5, k) for k in range(64)])
    px, py = np.meshgrid(x0, x0)
    got = orient_signs(12.0, 12.0, 24.0, 24.0, px, py)
    want = [[rational_sign(12.0, 12.0, 24.0, 24.0, x, y) for x in x0] for y in x0]
    assert got.tolist() == want
    assert {-1, 0, 1} <= set(got.ravel().tolist())


def test_inputs_far_apart_in_magnitude() -> None:
    """Beyond the expansion's range (a coordinate hundreds of orders of magnitude below the
    largest) the answer is still exact."""
    cases = [
        (0.0, 0.0, 1e-310, 1e-310, 1e10, 1e10),
        (1e-300, 3e-300, 2e-300, 6e-300, 1e100, 3e100),
        (5e-324, 0.0, 0.0, 5e-324, 1e-300, -1e-300 + 5e-324),
        (1e-200, 1.0, -1e-200, -1.0, 0.0, 5e-324),
    ]
    for v in cases:
        assert orient_sign(*v) == rational_sign(*v), v
        assert int(orient_signs(*(np.array([c]) for c in v))[0]) == rational_sign(*v)


def test_ring_area_signs_of_slivers_match_rationals() -> None:
    """The dissection orients rings by the sign of their area: on sliver rings far from the
    origin (area below the shoelace sum's rounding) it is still the rational one."""
    from cdt_cli.mesh.dissection import _area_signs

    rng = np.random.default_rng(11)
    rings, want = [], []
    for _ in range(300):
        x0, y0 = rng.uniform(-1e3, 1e3, 2)
        x1, y1 = x0 + rng.uniform(1, 500), y0 + rng.uniform(-500, 500)
        mid = (
            nudge((x0 + x1) / 2, int(rng.integers(-2, 3))),
            nudge((y0 + y1) / 2, int(rng.integers(-2, 3))),
        )
        ring = [(x0, y0), (x1, y1), mid] if rng.random() < 0.5 else [(x0, y0), mid, (x1, y1)]
        rings.append(ring)
        f = [(Fraction(x), Fraction(y)) for x, y in ring]
        area = sum(f[i][0] * f[i - 2][1] - f[i - 2][0] * f[i][1] for i in range(3))
        want.append((area > 0) - (area < 0))
    xy = np.array([p for r in rings for p in r])
    rid = np.repeat(np.arange(len(rings)), 3)
    assert _area_signs(xy, rid, len(rings)).astype(int).tolist() == want
    assert {-1, 0, 1} <= set(want)
