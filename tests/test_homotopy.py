"""Paths per homotopy class: the shortest path in a class against the paper's Algorithm 4 run
literally (relax one cutline crossing at a time until nothing moves), and the K alternatives
against a brute-force enumeration of every reduced encoding up to a length, on maps with one,
two and many obstacles."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest
from class_reference import reduced_walks
from cli_run import error_line, run_cli
from raster_check import path_crosses_blocked

import cdt_cli
from cdt_cli.planning.homotopy import cell_sequence, graph_of, reduce_walk


def _blocked(kind: str) -> np.ndarray:
    b = np.zeros((24, 32), bool)
    if kind == "one":
        b[9:15, 12:19] = True
    elif kind == "two":
        b[4:10, 8:14] = True
        b[14:20, 18:25] = True
    else:  # many
        for r, c in ((4, 5), (4, 16), (12, 10), (12, 22), (18, 4), (18, 17)):
            b[r : r + 3, c : c + 4] = True
    return b


def _map(tmp_path, kind: str):
    blocked = _blocked(kind)
    cv2.imwrite(str(tmp_path / f"{kind}.png"), np.where(blocked, 0, 255).astype(np.uint8))
    m = cdt_cli.build_map(tmp_path / f"{kind}.png", simplify=0)
    m.save(tmp_path / f"{kind}.cdtmap")
    return m, blocked


def _best_on(p, q, a, b) -> tuple[float, float]:
    """argmin over x on segment ab of |p - x| + |x - q| (reflect q if on p's side)."""
    d = (b[0] - a[0], b[1] - a[1])
    side = lambda z: d[0] * (z[1] - a[1]) - d[1] * (z[0] - a[0])  # noqa: E731
    if side(p) * side(q) > 0:
        dd = d[0] ** 2 + d[1] ** 2
        k = 2 * side(q) / dd
        q = (q[0] + k * d[1], q[1] - k * d[0])
    den = d[0] * (q[1] - p[1]) - d[1] * (q[0] - p[0])
    if den == 0:
        ts = [0.0, 1.0]
    else:
        t = ((p[0] - a[0]) * (q[1] - p[1]) - (p[1] - a[1]) * (q[0] - p[0])) / den
        ts = [min(1.0, max(0.0, t))]
    return min(
        ((a[0] + t * d[0], a[1] + t * d[1]) for t in ts),
        key=lambda x: math.dist(p, x) + math.dist(x, q),
    )


def algorithm4(graph, s, g, walk) -> float:
    """The paper's GetShortestPath: start at the cutlines' midpoints, relax each crossing to
    its best point between its neighbours, repeat until the length stops falling."""
    gates = [graph.portals[a][b] for a, b in zip(walk[:-1], walk[1:], strict=True)]
    xs = [s] + [((p[0] + q[0]) / 2, (p[1] + q[1]) / 2) for p, q in gates] + [g]
    cost = math.inf
    for _ in range(20000):
        for k in range(1, len(xs) - 1):
            xs[k] = _best_on(xs[k - 1], xs[k + 1], *gates[k - 1])
        new = sum(math.dist(p, q) for p, q in zip(xs[:-1], xs[1:], strict=True))
        if cost - new < 1e-13:
            return new
        cost = new
    return cost


def brute_force(m, s, g, max_cells: int) -> list[tuple[float, list[int]]]:
    """Every reduced walk from the start's cell to the goal's with at most ``max_cells``
    cells, with its Algorithm-4 length, shortest first."""
    graph = graph_of(m)
    first, target = min(m.locator.cells_at(s)), min(m.locator.cells_at(g))
    out = [(algorithm4(graph, s, g, w), w) for w in reduced_walks(graph, first, target, max_cells)]
    return sorted(out, key=lambda t: t[0])


def _free(m, blocked, n, seed):
    rng = np.random.default_rng(seed)
    pts = rng.uniform([0, 0], blocked.shape[::-1], (50 * n, 2))
    return [tuple(p) for p in pts[m.locate(pts) >= 0][:n].tolist()]


@pytest.mark.parametrize("kind, depth", [("one", 18), ("two", 16), ("many", 12)])
def test_alternatives_against_brute_force(tmp_path, kind, depth):
    m, blocked = _map(tmp_path, kind)
    pts = _free(m, blocked, 4, seed=len(kind))
    for s, g in ((pts[0], pts[1]), (pts[2], pts[3])):
        init = m.set_init(s)
        brute = brute_force(m, s, g, depth)
        k = min(6, len(brute))
        alts = init.alternatives(g, k)
        assert len(alts) == k
        # every alternative's walk is within the enumerated depth, so brute force saw it
        assert all(len(a.encoding) <= depth for a in alts)
        got = [a.length for a in alts]
        assert got == pytest.approx([b[0] for b in brute[:k]], rel=1e-9, abs=1e-9)
        assert got == sorted(got)
        assert len({tuple(a.encoding) for a in alts}) == k
        best = init.get_goal(g)
        assert got[0] == best.length and np.array_equal(alts[0].path, best.path)
        for a in alts:
            assert a.path[0].tolist() == list(s) and a.path[-1].tolist() == list(g)
            assert np.hypot(*np.diff(a.path, axis=0).T).sum() == pytest.approx(a.length)
            assert not path_crosses_blocked(blocked, a.path)
            assert reduce_walk(a.encoding) == a.encoding


def test_shortest_in_class_is_algorithm4_and_ignores_backtracks(tmp_path):
    m, blocked = _map(tmp_path, "two")
    s, g = _free(m, blocked, 2, seed=11)
    graph = graph_of(m)
    for length, walk in brute_force(m, s, g, 14)[:8]:
        c = m.shortest_in_class(s, g, walk)
        assert c.length == pytest.approx(length, rel=1e-9)
        assert c.encoding == walk
        assert not path_crosses_blocked(blocked, c.path)
        # a detour into a neighbour and straight back is the same class
        nb = next(iter(graph.portals[walk[0]]))
        detour = [walk[0], nb, *walk]
        assert m.shortest_in_class(s, g, detour).length == pytest.approx(c.length, rel=1e-12)


def test_cli_in_class_and_alternatives(tmp_path):
    m, blocked = _map(tmp_path, "one")
    s, g = _free(m, blocked, 2, seed=5)
    init_file = tmp_path / "s.cdtinit"
    code, _, err = run_cli(
        "set-init", tmp_path / "one.cdtmap", "--start", repr(s[0]), repr(s[1]), "-o", init_file
    )
    assert code == 0, err
    goal = ("--goal", repr(g[0]), repr(g[1]))
    code, out, err = run_cli("get-goal", init_file, *goal, "--encoding", "--format", "jsonl")
    best = json.loads(out)
    enc = ",".join(map(str, best["encoding"]))
    code, out, err = run_cli("get-goal", init_file, *goal, "--in-class", enc, "--format", "jsonl")
    assert code == 0, err
    row = json.loads(out)
    assert row["length"] == best["length"] and row["path"] == best["path"]
    assert reduce_walk(best["encoding"]) == row["encoding"]
    code, out, err = run_cli(
        "get-goal", init_file, *goal, "--alternatives", "3", "--format", "jsonl"
    )
    assert code == 0, err
    rows = [json.loads(x) for x in out.splitlines()]
    assert [r["rank"] for r in rows] == [0, 1, 2]
    assert rows[0]["length"] == best["length"] and rows[0]["path"] == best["path"]
    assert rows[1]["length"] > rows[0]["length"]
    # around the one obstacle the other way: the second class goes round the other side
    other = ",".join(map(str, rows[1]["encoding"]))
    code, out, _ = run_cli("get-goal", init_file, *goal, "--in-class", other, "--format", "jsonl")
    assert json.loads(out)["length"] == pytest.approx(rows[1]["length"], rel=1e-12)


@pytest.mark.parametrize(
    "args, message",
    [
        (("--in-class", "1,x"), "list of cell ids"),
        (("--in-class", "99999"), "not a cell of this map"),
        (("--alternatives", "0"), "at least 1"),
        (("--alternatives", "2", "--in-class", "1"), "exclude each other"),
    ],
)
def test_bad_class_options(tmp_path, args, message):
    m, blocked = _map(tmp_path, "one")
    s, g = _free(m, blocked, 2, seed=5)
    m.set_init(s).save(tmp_path / "s.cdtinit")
    code, _, err = run_cli(
        "get-goal", tmp_path / "s.cdtinit", "--goal", repr(g[0]), repr(g[1]), *args
    )
    assert message in error_line(code, err)


def test_unreachable_goal_has_no_class(tmp_path):
    blocked = np.zeros((20, 30), bool)
    blocked[:, 14:16] = True
    cv2.imwrite(str(tmp_path / "split.png"), np.where(blocked, 0, 255).astype(np.uint8))
    m = cdt_cli.build_map(tmp_path / "split.png", simplify=0)
    assert m.set_init((3.0, 3.0)).alternatives((25.0, 5.0), 3) == []
    assert len(cell_sequence(m.topology, m.locator, np.array([[3.0, 3.0], [5.0, 5.0]]))) >= 1


def test_cli_goals_outside_free_space_or_unreachable_still_answer_the_others(tmp_path):
    blocked = np.zeros((20, 30), bool)
    blocked[:, 14:16] = True
    blocked[5:9, 4:8] = True
    cv2.imwrite(str(tmp_path / "split.png"), np.where(blocked, 0, 255).astype(np.uint8))
    m = cdt_cli.build_map(tmp_path / "split.png", simplify=0)
    m.save(tmp_path / "split.cdtmap")
    m.set_init((2.0, 2.0)).save(tmp_path / "s.cdtinit")
    base = ("get-goal", tmp_path / "s.cdtinit", "--alternatives", "2", "--format", "jsonl")
    code, out, err = run_cli(*base, "--goal", "10", "15", "--goal", "6", "7")
    rows = [json.loads(x) for x in out.splitlines()]
    assert code == 4 and "inside an obstacle" in err
    assert [r["rank"] for r in rows[:2]] == [0, 1] and rows[2]["error"]
    code, out, _ = run_cli(*base, "--goal", "10", "15", "--goal", "25", "5")
    rows = [json.loads(x) for x in out.splitlines()]
    assert code == 3 and rows[-1]["reachable"] is False and len(rows) == 3
