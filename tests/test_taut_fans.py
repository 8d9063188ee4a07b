"""The per-corner lists the point-to-point search settles from (``taut_fans``).

Settling corner r reached from parent q reads only the side's list of r's fan: it must hold
every reflex corner of the fan that lies in the taut wedge of q -> r, and every outer cutline
of the fan that meets it, whatever q; and a corner whose wedge holds any of them must be
queued (the list's tips must say so). Checked here against the wedge rebuilt from its
definition with exact rational arithmetic, for every other corner of random maps as q (a
parent need not see r for the wedge to be defined, so this covers more than any search).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import HealthCheck, given, settings
from strategies import occupancy_grids, polygon_maps

from cdt_cli.geometry.polygons import free_space_from_mask
from cdt_cli.geometry.tolerances import FAN_ANGLE
from cdt_cli.mesh.dissection import dissect
from cdt_cli.planning._point_to_point import bridge_blocks, taut_fans
from cdt_cli.planning.setinit import CellGraph


def cross(o, a, b) -> Fraction:
    """(a - o) x (b - o), exactly."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def sign(v: Fraction) -> int:
    return (v > 0) - (v < 0)


def wedge(q, r, a, b):
    """(side, n) of the taut wedge of q -> r around r's ring neighbours a, b: the side both
    lie on and the nearer one; None where the path cannot bend round r or the wedge is the
    half-plane kept for a nearer neighbour on the line (settling then reads no list)."""
    sa, sb = sign(cross(q, r, a)), sign(cross(q, r, b))
    if sa >= 0 and sb >= 0 and sa + sb > 0:
        side = 1
    elif sa <= 0 and sb <= 0 and sa + sb < 0:
        side = -1
    else:
        return None
    n = b if side * sign(cross(r, a, b)) < 0 else a
    if sign(cross(q, r, n)) == 0:
        return None
    return side, n


def half_planes(q, r, n, side):
    """The wedge as two closed half-planes: f(p) >= 0 for both functions."""
    return (
        lambda p: side * cross(q, r, p),
        lambda p: -side * cross(r, n, p),
    )


def meets(hs, p0, p1) -> bool:
    """Whether segment p0 p1 meets the intersection of the half-planes (exact clipping of t)."""
    lo, hi = Fraction(0), Fraction(1)
    for h in hs:
        f0, f1 = h(p0), h(p1)  # linear in t: f0 + t (f1 - f0)
        if f0 < 0 and f1 < 0:
            return False
        if f0 < 0:
            lo = max(lo, f0 / (f0 - f1))
        elif f1 < 0:
            hi = min(hi, f0 / (f0 - f1))
    return lo <= hi


def tips_reach(tip, q, r, side) -> bool:
    """Whether a wedge from q -> r may hold something by the list's tips (as the search
    decides whether to queue r): the reflex tip not behind the ray q -> r (exactly), or the
    cutline tip not behind it by more than FAN_ANGLE (or unbounded)."""
    fq, fr = (Fraction(q[0]), Fraction(q[1])), (Fraction(r[0]), Fraction(r[1]))
    if tip[0] == tip[0] and side * sign(cross(fq, fr, (Fraction(tip[0]), Fraction(tip[1])))) >= 0:
        return True
    if tip[2] != tip[2]:
        return False
    if not np.isfinite(tip[2]):
        return True
    d = np.subtract(r, q)
    p = np.subtract(tip[2:], r)
    return side * (d[0] * p[1] - d[1] * p[0]) >= -FAN_ANGLE * np.hypot(*d) * np.hypot(*p)


def check_lists(topo) -> int:
    """Assert every exact wedge's content is in its list; returns the wedges checked."""
    graph = CellGraph.build(topo)
    n = len(topo.corners)
    xy = np.ascontiguousarray(np.vstack([graph.xy[:n], np.zeros((1, 2))]))
    prev, nxt = topo.ring_neighbours()
    block = bridge_blocks(graph.edge_ptr, graph.edge_cut, graph.edge_other)[0]
    tr_ptr, tr, te_ptr, te, wide, nears, tips = taut_fans(
        xy, prev, nxt, graph.fan_ptr, graph.fan_cells, graph.reflex_ptr, graph.reflex_ids,
        graph.edge_ptr, graph.edge_cut, graph.edge_other, graph.lines, block,
    )  # fmt: skip
    pts = [(Fraction(x), Fraction(y)) for x, y in topo.corners]
    reflex = set(int(v) for v in graph.reflex_ids)
    checked = 0
    for r in sorted(reflex):
        if wide[r]:
            continue
        fan = [int(c) for c in graph.fan_cells[graph.fan_ptr[r] : graph.fan_ptr[r + 1]]]
        for q in range(n):
            if pts[q] == pts[r]:
                continue
            w = wedge(pts[q], pts[r], pts[prev[r]], pts[nxt[r]])
            if w is None:
                continue
            side, near = w
            j = 2 * r + (side < 0)
            have_r = {tuple(e) for e in tr[tr_ptr[j] : tr_ptr[j + 1]].tolist()}
            have_e = {tuple(e) for e in te[te_ptr[j] : te_ptr[j + 1]].tolist()}
            assert pts[nears[j]] == near
            hs = half_planes(pts[q], pts[r], near, side)
            held = False
            for cell in fan:
                for v in graph.reflex_ids[graph.reflex_ptr[cell] : graph.reflex_ptr[cell + 1]]:
                    if v != r and all(h(pts[v]) >= 0 for h in hs):
                        assert (block[cell], v) in have_r, (r, q, int(v))
                        held = True
                for k in range(graph.edge_ptr[cell], graph.edge_ptr[cell + 1]):
                    other, c = int(graph.edge_other[k]), int(graph.edge_cut[k])
                    if other in fan:
                        continue
                    a, b = topo.cutlines[c]
                    if meets(hs, pts[a], pts[b]):
                        assert (block[cell], c, other, block[other]) in have_e, (r, q, c)
                        held = True
            if held:  # then the corner is queued: its tips say so
                assert tips_reach(tips[j], topo.corners[q], topo.corners[r], side), (r, q)
            checked += 1
    return checked


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(polygon_maps())
def test_lists_hold_every_taut_wedge_of_random_polygon_maps(drawn):
    polys, bounds = drawn
    check_lists(dissect(polys, bounds))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(occupancy_grids(max_side=14))
def test_lists_hold_every_taut_wedge_of_random_grids(grid):
    polys = free_space_from_mask(grid, simplify=0)
    if polys:
        h, w = grid.shape
        check_lists(dissect(polys, (0, 0, w, h)))


def test_the_check_sees_wedges():
    # a room with a pillar: the check above does look at wedges with content
    grid = np.zeros((12, 12), dtype=bool)
    grid[4:7, 5:8] = True
    polys = free_space_from_mask(grid, simplify=0)
    assert check_lists(dissect(polys, (0, 0, 12, 12))) > 0
