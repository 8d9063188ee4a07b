"""Homotopy classes of paths: the shortest path in a class, and the K shortest classes.

A path's *CDT encoding* is the sequence of convex cells it visits. The cells are glued along
cutlines, so the free space deforms onto the graph of cells and cutlines: two paths with the
same ends are homotopic exactly when their encodings become equal after *reduction*, i.e.
after deleting every immediate backtrack ``a, b, a -> a`` (leaving a cell through a cutline
and coming straight back through it). A reduced encoding is a walk in the cell graph without
backtracks, and every class has exactly one from a given start cell to a given goal cell.

The shortest path in a class (the paper's Algorithm 4, GetShortestPath) crosses the walk's
cutlines (its *portals*) in order, straight inside each convex cell. The paper relaxes one
crossing point at a time until the length stops falling; here the taut string is found
exactly by the funnel algorithm over the portals (Lee & Preparata; the "simple stupid funnel"
of navigation meshes): the lifted chain of cells is a simple polygon, in which the funnel gives
the geodesic.

The K shortest classes are found best-first over reduced walks from the start's cell: a walk
is ranked by a lower bound on every path that extends it (the geodesic to its last portal,
which is 1-Lipschitz along it, plus the straight distance to the goal), and a walk that ends
in the goal's cell by its exact in-class length. Classes come out shortest first.

Coordinates here are the topology's (the map's local frame).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from cdt_cli.errors import CdtError, point_text
from cdt_cli.mesh.locate import Locator
from cdt_cli.mesh.topology import Topology

Point = tuple[float, float]
# Points sampled on a walk's last portal for its lower bound (more: tighter, slower).
BOUND_SAMPLES = 5
# Walks expanded before the search for alternatives gives up (returns what it has).
MAX_EXPANSIONS = 200_000


@dataclass(frozen=True)
class CellGraph:
    """For each cell, its neighbours across cutlines and the portal to each, as
    (left, right) seen walking out of the cell (left = counter-clockwise side)."""

    portals: list[dict[int, tuple[Point, Point]]]

    @classmethod
    def build(cls, topo: Topology) -> CellGraph:
        xy = topo.corners.tolist()
        out: list[dict[int, tuple[Point, Point]]] = [{} for _ in range(topo.n_cells)]
        for cell in range(topo.n_cells):
            lo, hi = int(topo.cell_ptr[cell]), int(topo.cell_ptr[cell + 1])
            for k in range(lo, hi):
                cut = int(topo.cell_edge_cutline[k])
                if cut < 0:
                    continue
                a, b = topo.cell_corners[k], topo.cell_corners[lo + (k + 1 - lo) % (hi - lo)]
                c0, c1 = (int(c) for c in topo.cutline_cells[cut])
                other = c1 if c0 == cell else c0
                out[cell].setdefault(other, (tuple(xy[b]), tuple(xy[a])))
        return cls(out)


def reduce_walk(walk: list[int]) -> list[int]:
    """The reduced encoding: every backtrack a, b, a becomes a (and repeats a, a become a)."""
    out: list[int] = []
    for c in walk:
        if out and out[-1] == c:
            continue
        if len(out) >= 2 and out[-2] == c:
            out.pop()
            continue
        out.append(c)
    return out


def parse_encoding(text: str) -> list[int]:
    """An encoding as printed by ``get-goal --encoding``: cell ids joined by commas (or spaces)."""
    parts = text.replace(",", " ").split()
    if not parts:
        raise CdtError("an encoding is a list of cell ids, e.g. 3,7,12")
    try:
        return [int(p) for p in parts]
    except ValueError:
        raise CdtError(
            f"an encoding is a list of cell ids joined by commas, got {text!r}"
        ) from None


def check_walk(graph: CellGraph, locator: Locator, start: Point, goal: Point, walk: list[int]):
    """Refuse an encoding that is not a walk of the cell graph from the start to the goal."""
    n = len(graph.portals)
    bad = [c for c in walk if not 0 <= c < n]
    if bad:
        raise CdtError(f"cell {bad[0]} is not a cell of this map (0..{n - 1})")
    for a, b in zip(walk[:-1], walk[1:], strict=True):
        if a != b and b not in graph.portals[a]:
            raise CdtError(f"cells {a} and {b} share no cutline: not a walk of the cell graph")
    if walk[0] not in locator.cells_at(start):
        raise CdtError(f"the encoding starts in cell {walk[0]}, which does not hold the start")
    if walk[-1] not in locator.cells_at(goal):
        raise CdtError(f"the encoding ends in cell {walk[-1]}, which does not hold the goal")


def _portals(graph: CellGraph, walk: list[int]) -> list[tuple[Point, Point]]:
    return [graph.portals[a][b] for a, b in zip(walk[:-1], walk[1:], strict=True)]


def _area2(a: Point, b: Point, c: Point) -> float:
    """Twice the signed area of (a, b, c): > 0 when c is right of a -> b (clockwise)."""
    return (c[0] - a[0]) * (b[1] - a[1]) - (b[0] - a[0]) * (c[1] - a[1])


def funnel(start: Point, goal: Point, portals: list[tuple[Point, Point]]) -> list[Point]:
    """The taut string from ``start`` to ``goal`` through ``portals`` (left, right) in order,
    where consecutive portals bound one convex cell: the shortest such path (its turns are
    portal ends)."""
    gates = [(start, start), *portals, (goal, goal)]
    path = [start]
    apex = left = right = start
    apex_i = left_i = right_i = 0
    i = 1
    while i < len(gates):
        pl, pr = gates[i]
        turn = None  # the funnel side that the new portal crosses over: its end is a turn
        if _area2(apex, right, pr) <= 0.0:  # pr does not widen the funnel on the right
            if apex == right or _area2(apex, left, pr) > 0.0:
                right, right_i = pr, i
            else:
                turn = left, left_i
        if turn is None and _area2(apex, left, pl) >= 0.0:  # nor pl on the left
            if apex == left or _area2(apex, right, pl) < 0.0:
                left, left_i = pl, i
            else:
                turn = right, right_i
        if turn is None:
            i += 1
            continue
        apex, apex_i = turn
        if apex != path[-1]:
            path.append(apex)
        left = right = apex
        left_i = right_i = apex_i
        i = apex_i + 1
    if path[-1] != goal or len(path) == 1:
        path.append(goal)
    return path


def path_length(path: list[Point]) -> float:
    return sum(math.dist(p, q) for p, q in zip(path[:-1], path[1:], strict=True))


def shortest_in_class(
    graph: CellGraph, locator: Locator, start: Point, goal: Point, walk: list[int]
) -> tuple[float, np.ndarray, list[int]]:
    """(length, path, reduced encoding) of the shortest path from start to goal homotopic to
    a path with cell sequence ``walk`` (which must start and end in cells holding them)."""
    check_walk(graph, locator, start, goal, walk)
    red = reduce_walk(walk)
    path = funnel(start, goal, _portals(graph, red))
    return path_length(path), np.array(path, dtype=np.float64), red


def _bound(start: Point, goal: Point, prefix: list[tuple[Point, Point]], gate) -> float:
    """A lower bound on every path crossing ``prefix`` then ``gate`` and ending at the goal.

    h(x) = geodesic(start -> x through the prefix) + |x - goal| is 2-Lipschitz along the gate,
    so with samples ``d`` apart, h >= min(samples) - d everywhere on it.
    """
    (lx, ly), (rx, ry) = gate
    best = math.inf
    n = BOUND_SAMPLES
    for j in range(n):
        t = j / (n - 1)
        x = (lx + t * (rx - lx), ly + t * (ry - ly))
        best = min(best, path_length(funnel(start, x, prefix)) + math.dist(x, goal))
    return best - math.dist(gate[0], gate[1]) / (n - 1)


def alternatives(
    graph: CellGraph,
    locator: Locator,
    start: Point,
    goal: Point,
    k: int,
    *,
    component: np.ndarray | None = None,
    max_expansions: int = MAX_EXPANSIONS,
) -> list[tuple[float, np.ndarray, list[int]]]:
    """Up to ``k`` pairwise non-homotopic shortest paths, shortest first, each as
    (length, path, reduced encoding from the start's cell to the goal's cell).

    ``component``: the connected component of each cell (to answer "none" at once when the goal
    cannot be reached); ``max_expansions`` bounds the search on huge maps (fewer are returned).
    """
    if k < 1:
        raise CdtError(f"the number of alternatives must be at least 1, got {k}")
    s_cells, g_cells = locator.cells_at(start), locator.cells_at(goal)
    if not s_cells or not g_cells:
        raise CdtError("the start and the goal must be in free space")
    first, target = s_cells[0], g_cells[0]
    if component is not None and component[first] != component[target]:
        return []  # unreachable: no class at all
    straight = math.dist(start, goal)
    heap: list[tuple[float, int, tuple[int, ...], bool]] = [(straight, 0, (first,), False)]
    found: list[tuple[float, np.ndarray, list[int]]] = []
    counter = expansions = 0
    while heap and len(found) < k and expansions < max_expansions:
        value, _, walk, done = heapq.heappop(heap)
        if done:
            found.append(
                (value, np.array(funnel(start, goal, _portals(graph, list(walk)))), list(walk))
            )
            continue
        expansions += 1
        prefix = _portals(graph, list(walk))
        if walk[-1] == target:
            exact = path_length(funnel(start, goal, prefix))
            counter += 1
            heapq.heappush(heap, (exact, counter, walk, True))
        for nb, gate in graph.portals[walk[-1]].items():
            if len(walk) >= 2 and nb == walk[-2]:
                continue  # a backtrack: not a reduced walk
            lb = max(value, _bound(start, goal, prefix, gate))
            counter += 1
            heapq.heappush(heap, (lb, counter, (*walk, nb), False))
    return found


@dataclass
class ClassPath:
    """The shortest path of one homotopy class, in the map's frame."""

    start: Point
    goal: Point
    length: float
    path: np.ndarray  # (N, 2) start -> goal
    encoding: list[int]  # the reduced cell sequence naming the class

    @property
    def turns(self) -> int:
        return max(len(self.path) - 2, 0)

    def to_json(self) -> dict:
        return {
            "goal": list(self.goal),
            "reachable": True,
            "length": self.length,
            "path": self.path.tolist(),
            "encoding": self.encoding,
        }


def graph_of(m) -> CellGraph:
    """The map's cell graph with portals, built once per map."""
    g = m.__dict__.get("_homotopy_graph")
    if g is None:
        g = m.__dict__["_homotopy_graph"] = CellGraph.build(m.topology)
    return g


def _class_path(m, start: Point, goal: Point, local_path: np.ndarray, walk) -> ClassPath:
    path = m.to_user(local_path)
    path[0], path[-1] = start, goal  # the ends exactly as given
    length = float(np.hypot(*np.diff(path, axis=0).T).sum())
    return ClassPath(start, goal, length, path, list(walk))


def _local(m, p: Point) -> Point:
    x, y = m.to_local([p])[0].tolist()
    return x, y


def map_shortest_in_class(m, start: Point, goal: Point, encoding) -> ClassPath:
    """``Map.shortest_in_class``: points in the map's frame, encoding a list or "3,7,12"."""
    walk = parse_encoding(encoding) if isinstance(encoding, str) else [int(c) for c in encoding]
    for what, p in (("start", start), ("goal", goal)):
        why = m.describe_point(p)
        if why is not None:
            raise CdtError(f"{what} {point_text(p)} is {why}")
    _, path, red = shortest_in_class(
        graph_of(m), m.locator, _local(m, start), _local(m, goal), walk
    )
    return _class_path(m, start, goal, path, red)


def map_alternatives(m, start: Point, goal: Point, k: int) -> list[ClassPath]:
    """``Init.alternatives``: the k shortest classes from ``start`` to ``goal`` (map frame)."""
    why = m.describe_point(goal)
    if why is not None:
        raise CdtError(f"goal {point_text(goal)} is {why}")
    found = alternatives(
        graph_of(m),
        m.locator,
        _local(m, start),
        _local(m, goal),
        k,
        component=m.topology.cell_component,
    )
    return [_class_path(m, start, goal, path, walk) for _, path, walk in found]
