"""An independent reference for paths per homotopy class, in exact rationals.

The shortest path through a sequence of portals (the cutlines a reduced walk crosses) is
found as a shortest path in a DAG: its nodes are the start, every portal end (tagged with its
portal's index) and the goal; an edge joins two nodes when the straight segment between them
crosses every portal in between, in order (tested with ``fractions.Fraction``, no funnel).
Its turns are portal ends (a vertex of only one convex cell is never a reflex vertex of the
sleeve), so this is the taut string. The K shortest classes are then every reduced walk from
the canonical start cell to the canonical goal cell up to a length, sorted.
"""

from __future__ import annotations

import heapq
import math
from fractions import Fraction
from numbers import Integral

F = Fraction


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _span(p, q, a, b):
    """The closed range of t in [0, 1] with p + t (q - p) on segment ab (None: they miss)."""
    d = (q[0] - p[0], q[1] - p[1])
    e = (b[0] - a[0], b[1] - a[1])
    den = d[0] * e[1] - d[1] * e[0]
    w = (a[0] - p[0], a[1] - p[1])
    if den == 0:
        if _cross(p, q, a) != 0:
            return None  # parallel, apart
        dd = d[0] * d[0] + d[1] * d[1]
        ts = sorted(((z[0] - p[0]) * d[0] + (z[1] - p[1]) * d[1]) / dd for z in (a, b))
        lo, hi = max(ts[0], F(0)), min(ts[1], F(1))
        return (lo, hi) if lo <= hi else None
    t = (w[0] * e[1] - w[1] * e[0]) / den
    u = (w[0] * d[1] - w[1] * d[0]) / den
    return (t, t) if 0 <= t <= 1 and 0 <= u <= 1 else None


def _sees(p, q, gates) -> bool:
    """Segment p q crosses every gate in order (non-decreasing crossing parameters)."""
    if p == q:  # a point: on every gate between
        return all(_cross(a, b, p) == 0 and min(a, b) <= p <= max(a, b) for a, b in gates)
    t = F(0)
    for a, b in gates:
        s = _span(p, q, a, b)
        if s is None or s[1] < t:
            return False
        t = max(t, s[0])
    return True


def sleeve_path(start, goal, portals) -> tuple[float, list]:
    """(length, waypoints) of the shortest path start -> goal through ``portals`` in order."""
    pts = [(F(start[0]), F(start[1]))]
    gates = [tuple((F(x), F(y)) for x, y in g) for g in portals]
    nodes = [(0, pts[0])]
    for i, g in enumerate(gates, start=1):
        nodes += [(i, g[0]), (i, g[1])]
    nodes.append((len(gates) + 1, (F(goal[0]), F(goal[1]))))
    dist = {0: 0.0}
    back = {0: None}
    heap = [(0.0, 0)]
    while heap:
        d, k = heapq.heappop(heap)
        if d > dist[k]:
            continue
        i, p = nodes[k]
        if k == len(nodes) - 1:
            break
        for j in range(k + 1, len(nodes)):
            gj, q = nodes[j]
            if gj < i or not _sees(p, q, gates[i : gj - 1] if gj > i else []):
                continue
            nd = d + math.dist((float(p[0]), float(p[1])), (float(q[0]), float(q[1])))
            if nd < dist.get(j, math.inf):
                dist[j], back[j] = nd, k
                heapq.heappush(heap, (nd, j))
    end = len(nodes) - 1
    out, k = [], end
    while k is not None:
        out.append(tuple(float(v) for v in nodes[k][1]))
        k = back[k]
    return dist[end], out[::-1]


def reduced_walks(graph, origin: int, target: int, max_cells: int):
    """Every walk origin -> target of the cell graph without backtracks, of at most
    ``max_cells`` cells (depth first)."""
    stack = [[origin]]
    while stack:
        walk = stack.pop()
        if walk[-1] == target:
            yield walk
        if len(walk) == max_cells:
            continue
        for nb in graph.portals[walk[-1]]:
            if len(walk) < 2 or nb != walk[-2]:
                stack.append([*walk, nb])


def sides(graph, cells) -> list[int]:
    """The least cell of each group of ``cells`` (the cells holding one point) joined through
    cutlines among them: one group, except at a pinch, where the point has a side in each
    free region it touches and a walk reaches it from one side only."""
    left, out = set(cells), []
    while left:
        group, queue = set(), [min(left)]
        while queue:
            c = queue.pop()
            if c in group:
                continue
            group.add(c)
            queue += [nb for nb in graph.portals[c] if nb in left]
        out.append(min(group))
        left -= group
    return sorted(out)


def k_shortest_classes(graph, origins, targets, start, goal, max_cells: int):
    """Every reduced walk from a cell of ``origins`` to one of ``targets`` (cell ids, or one
    id) of at most ``max_cells`` cells with its sleeve length, shortest first."""
    origins = [origins] if isinstance(origins, Integral) else origins
    targets = [targets] if isinstance(targets, Integral) else targets
    out = []
    for origin in origins:
        for target in targets:
            for walk in reduced_walks(graph, origin, target, max_cells):
                portals = [graph.portals[a][b] for a, b in zip(walk[:-1], walk[1:], strict=True)]
                out.append((sleeve_path(start, goal, portals)[0], walk))
    return sorted(out, key=lambda t: t[0])
