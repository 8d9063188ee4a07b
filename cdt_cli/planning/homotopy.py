"""Homotopy classes of paths: the shortest path in a class, and the K shortest classes.

A path's *CDT encoding* is the sequence of convex cells it visits. The cells are glued along
cutlines, so the free space deforms onto the graph of cells and cutlines: two paths with the
same ends are homotopic exactly when their encodings become equal after *reduction*, i.e.
after deleting every immediate backtrack ``a, b, a -> a`` (leaving a cell through a cutline
and coming straight back through it). A reduced encoding is a walk in the cell graph without
backtracks, and every class has exactly one from a given start cell to a given goal cell.

That needs every corner where cells meet to be on a wall. A Steiner point of the dissection
(cdt_cli/mesh/fans.py: a corner in the open, cells all round it) is a vertex where the cells
around it make a cycle that is contractible, so there one class has many reduced walks, and
the funnel of a walk passing the point on the wrong side bends round it. Classes are therefore
searched and made taut on the same free space dissected without Steiner points
(``ClassCells``); paths are geometric, so a path is encoded in the map's own cells by its cell
sequence there, and a walk of the map's cells is carried over by the cell sequence of its own
funnel (a path of its class).

The shortest path in a class (the paper's Algorithm 4, GetShortestPath) crosses the walk's
cutlines (its *portals*) in order, straight inside each convex cell. The paper relaxes one
crossing point at a time until the length stops falling; here the taut string is found
exactly by the funnel algorithm over the portals (Lee & Preparata; the "simple stupid funnel"
of navigation meshes): the lifted chain of cells is a simple polygon, in which the funnel gives
the geodesic.

The K shortest classes: the first is GetGoal's own answer; the others are found best-first
over reduced walks from the start's canonical cell, a walk ranked by a lower bound on every
path that extends it (the geodesic to a point of its last portal plus GetGoal's distance from
there to the goal, bounded between samples by Lipschitz continuity), and a walk that ends in
the goal's canonical cell by its exact in-class length. Classes come out shortest first.

The encoding of a path (``cell_sequence``) and every turn of the funnel are decided by exact
orientation tests; no crossing point is ever rounded and then located.

Coordinates here are the topology's (the map's local frame).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from cdt_cli.errors import CdtError, point_text
from cdt_cli.geometry.predicates import orient_sign
from cdt_cli.geometry.tolerances import MACHINE_EPS
from cdt_cli.mesh.locate import Locator
from cdt_cli.mesh.topology import Topology
from cdt_cli.planning._funnel import advance as _advance
from cdt_cli.planning._funnel import polyline_length as path_length

Point = tuple[float, float]
# Times a walk comes off the queue and goes back with a tighter lower bound (its last portal
# sampled more finely where the bound is lowest) before it is expanded; more: fewer walks
# expanded, each dearer.
REFINE = 3
# Walks expanded before the search for alternatives gives up (returns what it has).
MAX_EXPANSIONS = 200_000


@dataclass(frozen=True)
class PortalGraph:
    """For each cell, its neighbours across cutlines and the portal to each, as
    (left, right) seen walking out of the cell (left = counter-clockwise side)."""

    portals: list[dict[int, tuple[Point, Point]]]

    @classmethod
    def build(cls, topo: Topology) -> PortalGraph:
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


def check_walk(graph: PortalGraph, locator: Locator, start: Point, goal: Point, walk: list[int]):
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


def _portals(graph: PortalGraph, walk: list[int]) -> list[tuple[Point, Point]]:
    return [graph.portals[a][b] for a, b in zip(walk[:-1], walk[1:], strict=True)]


def _orient(a: Point, b: Point, c: Point) -> int:
    """+1 when c is left of a -> b, -1 right, 0 on the line (exact)."""
    return orient_sign(a[0], a[1], b[0], b[1], c[0], c[1])


# The funnel's state after some gates (``_funnel.advance`` reads more into a new one): (turns
# so far, start first and the apex last; the apex's gate index; the left end and its gate
# index; the right end and its gate index; the next gate to read). Walks that share a
# prefix share its state.
Funnel = tuple[tuple[Point, ...], int, Point, int, Point, int, int]


def _start_funnel(start: Point) -> Funnel:
    return (start,), 0, start, 0, start, 0, 1


def funnel(start: Point, goal: Point, portals: list[tuple[Point, Point]]) -> list[Point]:
    """The taut string from ``start`` to ``goal`` through ``portals`` (left, right) in order,
    where consecutive portals bound one convex cell: the shortest such path. Its turns are
    portal ends where it truly bends (no waypoint lies straight between its neighbours)."""
    gates = ((start, start), *portals, (goal, goal))
    return _straighten([*_advance(gates, _start_funnel(start))[0], goal])


def _straighten(path: list[Point]) -> list[Point]:
    """Drop repeated points and points exactly on the straight segment between their
    neighbours (a collinear portal end is no turn)."""
    out: list[Point] = []
    for p in path:
        if out and out[-1] == p:
            continue
        while len(out) >= 2 and _orient(out[-2], out[-1], p) == 0 and _between(out[-2], out[-1], p):
            out.pop()
        out.append(p)
    return out if len(out) >= 2 else [path[0], path[-1]]


def _between(a: Point, b: Point, c: Point) -> bool:
    """For collinear a, b, c: b lies on the closed segment a c."""
    return min(a[0], c[0]) <= b[0] <= max(a[0], c[0]) and min(a[1], c[1]) <= b[1] <= max(a[1], c[1])


def _around(graph: PortalGraph, cells: list[int], cell: int) -> list[int]:
    """Cells from the least cell reachable from ``cell`` through cutlines among ``cells``
    (the cells holding one point), to ``cell``: the walk round that point to the canonical
    end of an encoding (a start or goal on a cutline or corner lies in several cells)."""
    allowed = set(cells)
    back = {cell: -1}
    queue = [cell]
    for cur in queue:
        for nb in graph.portals[cur]:
            if nb in allowed and nb not in back:
                back[nb] = cur
                queue.append(nb)
    out = [min(back)]
    while back[out[-1]] >= 0:
        out.append(back[out[-1]])
    return out


def canonical_walk(
    graph: PortalGraph, locator: Locator, start: Point, goal: Point, walk: list[int]
) -> list[int]:
    """The one reduced encoding of a class: from the least cell holding the start (that the
    walk's first cell reaches round the start) to the least holding the goal. On cells with
    no Steiner points (``ClassCells``), two walks name the same class exactly when their
    canonical walks are equal; equal canonical walks name one class on any cells."""
    head = _around(graph, locator.cells_at(start), walk[0])
    tail = _around(graph, locator.cells_at(goal), walk[-1])[::-1]
    return reduce_walk([*head[:-1], *walk, *tail[1:]])


def alternatives(
    graph: PortalGraph,
    locator: Locator,
    start: Point,
    goal: Point,
    k: int,
    *,
    first: tuple[float, np.ndarray, list[int]] | None = None,
    to_goal=None,
    component: np.ndarray | None = None,
    max_expansions: int = MAX_EXPANSIONS,
) -> list[tuple[float, np.ndarray, list[int]]]:
    """Up to ``k`` pairwise non-homotopic shortest paths, shortest first, each as
    (length, path, canonical encoding), on cells where each class has one reduced walk
    (``ClassCells``: no Steiner points).

    ``first``: the optimum when it is already known (GetGoal's answer, with its canonical
    walk): it is returned as is, and a K of 1 costs nothing more. ``to_goal(x, y)``: the exact
    distance to the goal of a point (GetGoal from the goal; the straight line when
    None). A walk is ranked by a lower bound of h(x) = geodesic to x on its last portal +
    to_goal(x) over that portal; h is 2-Lipschitz along it, so between two samples h_i, h_j
    a distance d apart it is at least (h_i + h_j) / 2 - d. A walk comes off the queue with
    three samples and goes back with more where its bound is lowest, ``REFINE`` times;
    only then is it expanded, so walks that cannot matter stay coarse and cheap.
    ``component``: each cell's connected component (an unreachable goal has no class at
    once); ``max_expansions`` bounds the search on huge maps (fewer classes are returned).
    """
    if k < 1:
        raise CdtError(f"the number of alternatives must be at least 1, got {k}")
    s_cells, g_cells = locator.cells_at(start), locator.cells_at(goal)
    if not s_cells or not g_cells:
        raise CdtError("the start and the goal must be in free space")
    if component is not None and component[min(s_cells)] != component[min(g_cells)]:
        return []  # unreachable: no class at all
    found = [first] if first is not None else []
    if len(found) >= k:
        return found
    skip = {tuple(first[2])} if first is not None else set()
    # one curve is one class: walks from both sides of a pinch give the one path that does not
    # move (a start on the pinch that is also the goal), which leaves by neither side
    seen = {_curve(first[1])} if first is not None else set()
    if to_goal is None:
        to_goal = lambda x, y: path_length([(x, y), goal])  # noqa: E731
    # walks leave from, and end in, the canonical cell of each side of the start and of the
    # goal: a point on a pinch lies in cells on both sides of it, and a walk reaches it only
    # from its own side (elsewhere there is one side, its least cell)
    targets = {_around(graph, g_cells, c)[0] for c in g_cells}
    # only from a side joined to the goal's by cutlines: from the other side of a pinch the
    # start lies on, no walk reaches the goal, and the walks round its holes never end (the
    # search ran on to its expansion budget, minutes, with the answer already found)
    joined = _joined(graph, targets)
    origins = sorted({_around(graph, s_cells, c)[0] for c in s_cells} & joined)
    # (bound, tie, walk, gates, funnel state, samples [(t, h)], rounds, class path once done)
    heap: list = [
        (0.0, i, (c,), ((start, start),), _start_funnel(start), [], REFINE, None)
        for i, c in enumerate(origins)
    ]
    counter, expansions = len(heap), 0
    while heap and len(found) < k and expansions < max_expansions:
        value, _, walk, gates, state, samples, rounds, done = heapq.heappop(heap)
        if done is not None:
            # a finished class: nothing left can beat it (unless it is a curve found already)
            curve = _curve(done)
            if walk not in skip and curve not in seen:
                seen.add(curve)
                found.append((value, np.array(done, dtype=np.float64), list(walk)))
            continue
        if rounds < REFINE:
            samples = _refine(gates, state, samples, to_goal)
            counter += 1
            bound = max(value, _lower_bound(gates[-1], samples))
            heapq.heappush(heap, (bound, counter, walk, gates, state, samples, rounds + 1, None))
            continue
        expansions += 1
        if walk[-1] in targets:
            path = _straighten([*_advance(gates, state, ((goal, goal),))[0], goal])
            counter += 1
            heapq.heappush(heap, (path_length(path), counter, walk, gates, state, [], 0, path))
        for nb, gate in graph.portals[walk[-1]].items():
            if len(walk) >= 2 and nb == walk[-2]:
                continue  # a backtrack: not a reduced walk
            child_gates = (*gates, gate)
            child = _advance(child_gates, state)
            samples = _refine(child_gates, child, [], to_goal)
            counter += 1
            bound = max(value, _lower_bound(gate, samples))
            entry = (bound, counter, (*walk, nb), child_gates, child, samples, 0, None)
            heapq.heappush(heap, entry)
    return found


def _joined(graph: PortalGraph, cells: set[int]) -> set[int]:
    """The cells a walk of the portal graph reaches from ``cells`` (their own included)."""
    out, todo = set(cells), list(cells)
    while todo:
        for nb in graph.portals[todo.pop()]:
            if nb not in out:
                out.add(nb)
                todo.append(nb)
    return out


def _curve(path) -> tuple:
    """A path's waypoints as a hashable key."""
    return tuple(map(tuple, np.asarray(path, dtype=np.float64).tolist()))


def _refine(gates, state: Funnel, samples: list[tuple[float, float]], to_goal):
    """More samples (t, h(t)) of the last gate, in order of t: both ends and the middle at
    first, then the midpoint of every interval whose Lipschitz bound is below the least
    sample (only those can hold a lower h; the others cannot lower the walk's bound)."""
    if samples:
        length = path_length([gates[-1][0], gates[-1][1]])
        least = min(h for _, h in samples)
        ts = [
            (ta + tb) / 2
            for (ta, ha), (tb, hb) in zip(samples[:-1], samples[1:], strict=True)
            if (ha + hb) / 2 - (tb - ta) * length < least
        ]
    else:
        ts = [0.0, 0.5, 1.0]
    if not ts:
        return samples
    new = []
    for t in ts:
        x, moved = _on_gate(gates[-1], t)
        h = path_length([*_advance(gates, state, ((x, x),))[0], x]) + to_goal(*x)
        new.append((t, h - 2 * moved))
    return sorted(samples + new)


def _on_gate(gate: tuple[Point, Point], t: float) -> tuple[Point, float]:
    """The point at ``t`` of a gate (left, right), and how far it was moved to get there.

    The ends are the gate's own corners. An interior point rounds off the gate's line; one
    that rounds behind it (back into the cell the walk leaves) makes the funnel go out to the
    gate's far end and back when the apex is the gate's other end (54.98 for a point 37.61
    along the walk once: a bound too high, classes out of order), so it is moved across by a
    step along the gate's normal, doubled until the exact orientation has it on the line or
    beyond. h is 2-Lipschitz, so h there minus twice the step is a lower bound on the gate."""
    (lx, ly), (rx, ry) = gate
    if t == 0.0 or t == 1.0:
        return gate[0] if t == 0.0 else gate[1], 0.0
    x = (lx + t * (rx - lx), ly + t * (ry - ly))
    nx, ny = ly - ry, rx - lx  # left of left -> right: the side the walk goes on to
    norm = path_length([(0.0, 0.0), (nx, ny)])
    step = MACHINE_EPS * (abs(lx) + abs(ly) + abs(rx) + abs(ry) + 1.0)
    moved = 0.0
    while _orient(gate[0], gate[1], x) < 0:
        x = (x[0] + step * nx / norm, x[1] + step * ny / norm)
        moved += step
        step *= 2
    return x, moved


def _lower_bound(gate: tuple[Point, Point], samples: list[tuple[float, float]]) -> float:
    """min over the gate of a 2-Lipschitz h known at ``samples`` (t, h(t)): between two
    samples h_a, h_b a distance d apart, h >= (h_a + h_b) / 2 - d."""
    length = path_length([gate[0], gate[1]])
    return min(
        (ha + hb) / 2 - (tb - ta) * length
        for (ta, ha), (tb, hb) in zip(samples[:-1], samples[1:], strict=True)
    )


def cell_sequence(topo: Topology, locator: Locator, path: np.ndarray) -> list[int]:
    """The cells a local-frame path visits in order: its CDT encoding (the paper's Gamma).

    Every decision is an exact orientation test on the path's own floats (no exit point is
    ever computed): in a convex cell a segment leaves where the cell's boundary crosses the
    segment's line from its right to its left, through an edge's interior (into the cell
    across that cutline) or through a corner on the line (the forward-most one). At a point
    on several cells (a corner, a turn, a start on a cutline) the walk goes round that point
    through the cells holding it, nearest first, to the first cell that holds the next piece
    of the path: every cell listed is one the path could be pushed into, so the sequence
    names the path's class.
    """
    pts = [(float(x), float(y)) for x, y in np.asarray(path, dtype=np.float64).tolist()]
    walker = _Walker(topo, locator)
    seq: list[int] = []
    for p, q in zip(pts[:-1], pts[1:], strict=True):
        if p == q:
            continue
        if not seq:
            first = [c for c in locator.cells_at(p) if walker.holds_start(c, p, q)]
            if not first:
                return []
            seq.append(min(first))
        else:
            seq.extend(walker.round_point(seq[-1], p, q))
        walker.through(seq, p, q)
    if not seq and pts:
        seq = sorted(locator.cells_at(pts[0]))[:1]
    return seq


class _Walker:
    """Exact tests of one segment against the convex cells (see ``cell_sequence``)."""

    def __init__(self, topo: Topology, locator: Locator) -> None:
        self.topo = topo
        self.edges = locator.edge_xy
        self._cells: dict[int, list[tuple[float, float, float, float, int]]] = {}

    def cell(self, c: int) -> list[tuple[float, float, float, float, int]]:
        """Cell c's ccw edges (ax, ay, bx, by, the cell across, -1 for a wall)."""
        got = self._cells.get(c)
        if got is None:
            t = self.topo
            lo, hi = int(t.cell_ptr[c]), int(t.cell_ptr[c + 1])
            cuts = t.cell_edge_cutline[lo:hi].tolist()
            got = []
            for (ax, ay, bx, by), cut in zip(self.edges[lo:hi].tolist(), cuts, strict=True):
                other = -1
                if cut >= 0:
                    c0, c1 = t.cutline_cells[cut].tolist()
                    other = c1 if c0 == c else c0
                got.append((ax, ay, bx, by, other))
            self._cells[c] = got
        return got

    def contains(self, c: int, p: Point) -> bool:
        return all(orient_sign(ax, ay, bx, by, *p) >= 0 for ax, ay, bx, by, _ in self.cell(c))

    def holds_start(self, c: int, p: Point, q: Point) -> bool:
        """Whether closed cell c holds p and the segment's first stretch from p toward q."""
        for ax, ay, bx, by, _ in self.cell(c):
            s = orient_sign(ax, ay, bx, by, *p)
            # p on the edge's line: q - p points into the cell, or along the edge
            if s < 0 or (s == 0 and orient_sign(ax, ay, bx, by, *q) < 0):
                return False
        return True

    def round_point(self, c: int, p: Point, q: Point) -> list[int]:
        """From cell c (holding p) to the nearest cell holding the stretch p -> q, going round
        p through cells that hold it (breadth first over cutlines): the cells entered."""
        if self.holds_start(c, p, q):
            return []
        back = {c: -1}
        queue = [c]
        for cur in queue:
            for *_, nb in self.cell(cur):
                if nb < 0 or nb in back or not self.contains(nb, p):
                    continue
                back[nb] = cur
                if self.holds_start(nb, p, q):
                    out = [nb]
                    while back[out[-1]] != c:
                        out.append(back[out[-1]])
                    return out[::-1]
                queue.append(nb)
        raise CdtError(f"the path leaves the free space at ({p[0]:g}, {p[1]:g})")

    def through(self, seq: list[int], p: Point, q: Point) -> None:
        """Append the cells that segment p -> q enters after ``seq[-1]`` (which holds its
        stretch from p) up to the first cell holding q."""
        px, py = p
        qx, qy = q
        along = (
            (lambda v: v[0] if qx > px else -v[0])
            if qx != px
            else (lambda v: v[1] if qy > py else -v[1])
        )  # order of points of the segment's line, forward (exact: no arithmetic)
        for _ in range(4 * self.topo.n_cells + 4):
            c = seq[-1]
            edges = self.cell(c)
            if all(orient_sign(ax, ay, bx, by, qx, qy) >= 0 for ax, ay, bx, by, _ in edges):
                return
            side = [orient_sign(px, py, qx, qy, ax, ay) for ax, ay, *_ in edges]
            n = len(edges)
            # leaving through an edge's interior: its start right of the line, its end left
            out = [k for k in range(n) if side[k] < 0 and side[(k + 1) % n] > 0]
            if out:
                nb = edges[out[0]][4]
                if nb < 0:
                    raise CdtError("the path crosses a wall")
                seq.append(nb)
                continue
            on_line = [(edges[k][0], edges[k][1]) for k in range(n) if side[k] == 0]
            if not on_line:
                raise CdtError("the path leaves its cell")
            corner = max(on_line, key=along)  # leaving through the forward-most corner
            seq.extend(self.round_point(c, corner, q))
        raise CdtError("the path's cell walk does not end")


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


def graph_of(m) -> PortalGraph:
    """The map's cell graph with portals, built once per map."""
    g = m.__dict__.get("_homotopy_graph")
    if g is None:
        g = m.__dict__["_homotopy_graph"] = PortalGraph.build(m.topology)
    return g


@dataclass(frozen=True)
class ClassCells:
    """A dissection of a map's free space where each class has one reduced walk (no Steiner
    points): the map's own (``own``), or the same free space dissected without them."""

    topo: Topology
    locator: Locator
    graph: PortalGraph
    own: bool


def class_cells(m) -> ClassCells:
    """The map's ``ClassCells``, built once per map (a map with Steiner rings is dissected
    again without them: about as long as its build's dissection)."""
    got = m.__dict__.get("_homotopy_cells")
    if got is None:
        if m.topology.has_steiner:
            from cdt_cli.mesh.dissection import without_steiner  # builds: shapely, pythoncdt

            topo = without_steiner(m.topology)
            got = ClassCells(topo, Locator.build(topo), PortalGraph.build(topo), own=False)
        else:
            got = ClassCells(m.topology, m.locator, graph_of(m), own=True)
        m.__dict__["_homotopy_cells"] = got
    return got


def _own(m) -> ClassCells:
    """The map's own cells (its encodings' cells), whatever its ``class_cells``."""
    return ClassCells(m.topology, m.locator, graph_of(m), own=True)


def _carried(cells: ClassCells, start: Point, goal: Point, path) -> list[int]:
    """The canonical walk on ``cells`` of a local-frame path from start to goal."""
    walk = cell_sequence(cells.topo, cells.locator, np.asarray(path, dtype=np.float64))
    return canonical_walk(cells.graph, cells.locator, start, goal, walk)


def _taut(m, start: Point, goal: Point, walk: list[int]) -> list[Point]:
    """The shortest path of the class of the map's reduced ``walk``: its funnel, made taut again
    on the map's ``ClassCells`` when the map has Steiner points (where the funnel may bend round
    one: the class's shortest path does not)."""
    path = funnel(start, goal, _portals(graph_of(m), walk))
    cells = class_cells(m)
    if cells.own:
        return path
    return funnel(start, goal, _portals(cells.graph, _carried(cells, start, goal, path)))


def _class_path(m, start: Point, goal: Point, local_path: np.ndarray, walk) -> ClassPath:
    """A local-frame class path in the map's frame: its length is the local one times the
    frame's unit (a power of two), as GetGoal's, and its ends are the points as given."""
    path = m.to_user(local_path)
    path[0], path[-1] = start, goal
    return ClassPath(start, goal, path_length(local_path.tolist()) * m.unit, path, list(walk))


def _local(m, p: Point) -> Point:
    x, y = m.to_local([p])[0].tolist()
    return x, y


def _check_free(m, **points: Point) -> None:
    for what, p in points.items():
        why = m.describe_point(p)
        if why is not None:
            raise CdtError(f"{what} {point_text(p)} is {why}")


def map_shortest_in_class(m, start: Point, goal: Point, encoding, init=None) -> ClassPath:
    """``Map.shortest_in_class``: points in the map's frame, encoding a list or "3,7,12".

    With ``init`` (SetInit from this start), the class of GetGoal's path is answered by
    GetGoal itself, so the encoding that ``get-goal --encoding`` prints gives its very path
    and length back, bit for bit."""
    walk = parse_encoding(encoding) if isinstance(encoding, str) else [int(c) for c in encoding]
    _check_free(m, start=start, goal=goal)
    graph, locator = graph_of(m), m.locator
    s, g = _local(m, start), _local(m, goal)
    check_walk(graph, locator, s, g, walk)
    red = reduce_walk(walk)
    if init is not None:
        best = init.get_goal(goal)
        if best.local_path is not None and canonical_walk(
            graph, locator, s, g, red
        ) == canonical_walk(graph, locator, s, g, init.encoding(best)):
            return ClassPath(start, goal, best.length, best.path, red)
    path = np.array(_taut(m, s, g, red), dtype=np.float64)
    return _class_path(m, start, goal, path, red)


def map_alternatives(init, goal: Point, k: int) -> list[ClassPath]:
    """``Init.alternatives``: the k shortest classes from the init's start to ``goal`` (map
    frame). The first is GetGoal's own answer; for more, GetGoal from the goal ranks walks."""
    if k < 1:
        raise CdtError(f"the number of alternatives must be at least 1, got {k}")
    m = init.map
    _check_free(m, goal=goal)
    graph, locator = graph_of(m), m.locator
    start = init.start
    s, g = _local(m, start), _local(m, goal)
    best = init.get_goal(goal)
    if best.local_path is None:
        return []
    walk = canonical_walk(graph, locator, s, g, init.encoding(best))
    first = ClassPath(start, goal, best.length, best.path, walk)
    if k <= 1:
        return [first]
    back = m.set_init(goal)
    cells = class_cells(m)
    found = alternatives(
        cells.graph,
        cells.locator,
        s,
        g,
        k,
        first=(best.length, best.local_path, _carried(cells, s, g, best.local_path)),
        to_goal=lambda x, y: back.planner.answer_one(x, y)[0],
        component=cells.topo.cell_component,
    )
    return [first] + [
        _class_path(m, start, goal, p, w if cells.own else _carried(_own(m), s, g, p))
        for _, p, w in found[1:]
    ]
