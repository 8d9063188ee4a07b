"""cdt pairs / Map.pairs: one SetInit per distinct start, rows in input order, equal to one
SetInit per line; --jobs 1, --jobs N and a Dask cluster give the same answers; on a MovingAI
scenario the any-angle length never exceeds the octile optimum (an independent grid Dijkstra)."""

from __future__ import annotations

import heapq
import json
import math
import types
from pathlib import Path

import numpy as np
import pytest
from cli_run import error_line, run_cli

import cdt_cli

SQRT2 = math.sqrt(2.0)


def _write_movingai(path, blocked: np.ndarray) -> None:
    h, w = blocked.shape
    rows = ["".join("@" if b else "." for b in row) for row in blocked]
    path.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows) + "\n")


def _octile(blocked: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> float:
    """MovingAI's octile optimum: 8-connected cells, a diagonal needs both side cells free."""
    h, w = blocked.shape
    dist = {s: 0.0}
    heap = [(0.0, s)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == g:
            return d
        if d > dist[(x, y)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx, dy) == (0, 0) or not (0 <= nx < w and 0 <= ny < h) or blocked[ny, nx]:
                    continue
                if dx and dy and (blocked[y, nx] or blocked[ny, x]):
                    continue
                nd = d + (SQRT2 if dx and dy else 1.0)
                if nd < dist.get((nx, ny), math.inf):
                    dist[(nx, ny)] = nd
                    heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """A 36x28 MovingAI grid with random blocks and a wall, built pixel-exact, and a .scen
    (with repeated starts) whose optimum column is the octile optimum."""
    d = tmp_path_factory.mktemp("pairs")
    rng = np.random.default_rng(7)
    blocked = rng.random((28, 36)) < 0.18
    blocked[5:23, 17] = True
    _write_movingai(d / "g.map", blocked)
    m = cdt_cli.build_map(d / "g.map", simplify=0)
    m.save(d / "g.cdtmap")
    free = np.argwhere(~blocked)[:, ::-1]  # (x, y) of free cells
    lines, cells = [], []
    starts = free[rng.choice(len(free), 6, replace=False)]
    for k in range(30):
        s = starts[k % 4] if k < 20 else starts[4 + k % 2]
        gcell = free[rng.integers(len(free))]
        opt = _octile(blocked, tuple(s), tuple(gcell))
        if not math.isfinite(opt):
            continue
        lines.append(f"0\tg.map\t36\t28\t{s[0]}\t{s[1]}\t{gcell[0]}\t{gcell[1]}\t{opt:.8f}")
        cells.append((s, gcell, opt))
    (d / "g.map.scen").write_text("version 1\n" + "\n".join(lines) + "\n")
    return d, m, cells


def _rows(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines()]


def test_scen_equals_one_set_init_per_line_and_beats_octile(grid):
    d, m, cells = grid
    code, out, err = run_cli("pairs", d / "g.cdtmap", "--scen", d / "g.map.scen", "--jobs", "1")
    assert code == 0, err
    rows = _rows(out)
    assert len(rows) == len(cells)
    for row, (s, g, opt) in zip(rows, cells, strict=True):
        assert row["start"] == [float(s[0]), float(s[1])]
        assert row["goal"] == [float(g[0]), float(g[1])]
        single = m.set_init(tuple(map(float, s))).get_goal(tuple(map(float, g)))
        assert row["reachable"] and single.reachable
        assert row["length"] == pytest.approx(single.length, rel=1e-12)
        assert row["length"] <= opt + 1e-9
        path = np.array(row["path"])
        assert path[0].tolist() == row["start"] and path[-1].tolist() == row["goal"]
        assert np.hypot(*np.diff(path, axis=0).T).sum() == pytest.approx(row["length"])


def test_jobs_1_and_jobs_2_print_the_same(grid):
    d, _, _ = grid
    outs = [
        run_cli("pairs", d / "g.cdtmap", "--scen", d / "g.map.scen", "--jobs", j, "--format", f)
        for j in ("1", "2")
        for f in ("csv", "json")
    ]
    assert all(o[0] == 0 for o in outs), [o[2] for o in outs]
    assert outs[0][1] == outs[2][1] and outs[1][1] == outs[3][1]
    header = outs[0][1].splitlines()[0]
    assert header.startswith("start_x,start_y,goal_x,goal_y,reachable,length")
    assert len(json.loads(outs[1][1])) == len(grid[2])
    code, out, _ = run_cli(
        "pairs", d / "g.cdtmap", "--scen", d / "g.map.scen", "--jobs", "1", "--format", "geojson"
    )
    features = json.loads(out)["features"]
    assert code == 0 and [f["properties"]["start"] for f in features] == [
        r["start"] for r in json.loads(outs[1][1])
    ]


def test_random_pairs_in_input_order(grid):
    d, m, _ = grid
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 36, (200, 2)) * [1, 28 / 36]
    pts = pts[m.locate(pts) >= 0]
    starts = pts[rng.integers(0, 5, 40)]  # five distinct starts, interleaved
    goals = pts[rng.integers(0, len(pts), 40)]
    text = "".join(
        "{!r},{!r} {!r} {!r}\n".format(*s, *g)
        for s, g in zip(starts.tolist(), goals.tolist(), strict=True)
    )
    code, out, err = run_cli("pairs", d / "g.cdtmap", "--pairs", "-", "--jobs", "2", stdin=text)
    assert code in (0, 3), err
    rows = _rows(out)
    inits = {}
    for row, s, g in zip(rows, starts, goals, strict=True):
        assert row["start"] == s.tolist() and row["goal"] == g.tolist()
        init = inits.setdefault(tuple(s), m.set_init(tuple(s)))
        want = init.get_goal(tuple(g))
        assert row["reachable"] == want.reachable
        if want.reachable:
            assert row["length"] == pytest.approx(want.length, rel=1e-12)
    py = m.pairs(starts, goals, jobs=1)
    assert [{**r.to_json(), "turns": r.turns if r.reachable else None} for r in py] == rows


def test_dask_cluster_equals_jobs_1(grid):
    distributed = pytest.importorskip("distributed")
    d, m, _ = grid
    code, serial, err = run_cli("pairs", d / "g.cdtmap", "--scen", d / "g.map.scen", "--jobs", "1")
    assert code == 0, err
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        code, out, err = run_cli(
            "pairs",
            d / "g.cdtmap",
            "--scen",
            d / "g.map.scen",
            "--scheduler",
            cluster.scheduler_address,
        )
    assert code == 0, err
    assert out == serial


def test_bad_pairs_are_one_line_errors(grid):
    d, m, _ = grid
    code, out, err = run_cli("pairs", d / "g.cdtmap", "--pairs", "-", stdin="1,2,3\n")
    assert code == 2 and err.startswith("cdt: error: -:1: expected") and "\n" not in err.strip()
    code, _, err = run_cli("pairs", d / "g.cdtmap", "--pairs", "-", "--jobs", "0", stdin="")
    assert code == 2 and "--jobs" in err
    code, _, err = run_cli("pairs", d / "g.cdtmap", "--scen", d / "missing.scen")
    assert code == 2 and "missing.scen" in err
    code, _, err = run_cli(
        "pairs", d / "g.cdtmap", "--scen", d / "g.map.scen", "--scheduler", "nonsense::"
    )
    assert code == 2 and "expected tcp://HOST:PORT" in err and err.count("\n") == 1


def test_a_start_in_an_obstacle_fails_only_its_rows(grid):
    d, m, cells = grid
    blocked_pt = next(
        (x + 0.5, y + 0.5)
        for y in range(28)
        for x in range(36)
        if m.locate([(x + 0.5, y + 0.5)])[0] < 0
    )
    s, g, _ = cells[0]
    text = f"{blocked_pt[0]},{blocked_pt[1]},{g[0]},{g[1]}\n{s[0]},{s[1]},{g[0]},{g[1]}\n"
    code, out, err = run_cli("pairs", d / "g.cdtmap", "--pairs", "-", "--jobs", "1", stdin=text)
    rows = _rows(out)
    assert code == 4 and "inside an obstacle" in err
    assert rows[0]["reachable"] is False and "inside an obstacle" in rows[0]["error"]
    assert rows[1]["reachable"] is True


def test_movingai_scenario_against_polyanya_and_octile(tmp_path):
    """A real scenario (tests/data, see its SOURCES.md): every row equals one SetInit for its
    line, Polyanya's Euclidean optimum, and is never above the scenario's octile optimum."""
    from movingai_scen import load_cases

    data = Path(__file__).parent / "data" / "movingai-polyanya" / "dao"
    m = cdt_cli.build_map(data / "den403d.map", simplify=0)
    m.save(tmp_path / "den.cdtmap")
    scen = data / "den403d.map.scen"
    code, out, err = run_cli("pairs", tmp_path / "den.cdtmap", "--scen", scen, "--jobs", "2")
    rows = _rows(out)
    _, cases = load_cases(data / "den403d.map")
    octile = [float(line.split("\t")[8]) for line in scen.read_text().splitlines()[1:] if line]
    assert code in (0, 3), err
    assert len(rows) == len(cases) == len(octile) > 200
    inits = {}
    for row, (s, g, polyanya), opt in zip(rows, cases, octile, strict=True):
        assert row["start"] == list(s) and row["goal"] == list(g)
        if not math.isfinite(polyanya):
            assert row["reachable"] is False
            continue
        assert row["length"] == pytest.approx(polyanya, rel=1e-7, abs=1e-7)
        assert row["length"] <= opt + 1e-5  # the .scen rounds its optimum to 5 decimals
        init = inits.setdefault(tuple(s), m.set_init(s))
        assert row["length"] == pytest.approx(init.get_goal(g).length, rel=1e-12)


@pytest.mark.parametrize("method", ["p2p", "auto", "setinit"])
def test_worker_processes_answer_by_the_method_asked(grid, tmp_path, monkeypatch, method):
    # the pool's start method ("fork") once overwrote the pairs method in _run_local, so every
    # worker answered each start with a whole SetInit, whatever --method said
    import multiprocessing

    from cdt_cli.planning import pairs as pairs_module

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.fail("this test needs fork, which Linux has")
    log = tmp_path / "methods.txt"
    real = pairs_module.answer_groups

    def spy(m, groups, how):
        with log.open("a") as f:  # written by each worker (forked: it inherits the spy)
            f.write(how.method + "\n")
        return real(m, groups, how)

    monkeypatch.setattr(pairs_module, "answer_groups", spy)
    _, m, cells = grid
    starts = [tuple(map(float, s)) for s, _, _ in cells]
    goals = [tuple(map(float, g)) for _, g, _ in cells]
    got = m.pairs(starts, goals, jobs=2, method=method)
    assert set(log.read_text().split()) == {method}
    want = m.pairs(starts, goals, jobs=1, method=method)
    assert [r.length for r in got] == [r.length for r in want]


def test_a_cluster_that_loses_the_work_is_a_one_line_error(grid, monkeypatch):
    """A worker killed mid-run (out of memory, shut down) is the cluster's failure, not a bug
    of cdt: exit 2 naming the scheduler and the cause, not 'internal error'."""
    distributed = pytest.importorskip("distributed")
    d, _, _ = grid

    def killed(self, futures, **kwargs):
        worker = types.SimpleNamespace(address="tcp://10.0.0.7:40000")
        raise distributed.KilledWorker("answer_groups-0", worker, 3)

    monkeypatch.setattr(distributed.Client, "gather", killed)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        code, out, err = run_cli(
            "pairs", d / "g.cdtmap", "--scen", d / "g.map.scen",
            "--scheduler", cluster.scheduler_address,
        )  # fmt: skip
    line = error_line(code, err)
    assert "lost the work: KilledWorker" in line and cluster.scheduler_address in line
    assert out == ""
