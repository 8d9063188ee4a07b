"""Several sources: one SetInit seeded with every start answers the distance to the nearest one
(the minimum over single-start inits) and names it; the .cdtinit keeps every start."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from cli_run import run_cli

import cdt_cli


def _grid_map(tmp_path, seed: int):
    rng = np.random.default_rng(seed)
    img = np.where(rng.random((30, 40)) < 0.2, 0, 255).astype(np.uint8)
    img[4:26, 20] = 0
    cv2.imwrite(str(tmp_path / f"g{seed}.png"), img)
    m = cdt_cli.build_map(tmp_path / f"g{seed}.png", simplify=0)
    m.save(tmp_path / f"g{seed}.cdtmap")
    pts = rng.uniform(0, 1, (2000, 2)) * [40, 30]
    return m, pts[m.locate(pts) >= 0]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_every_answer_is_the_nearest_start(tmp_path, seed):
    m, free = _grid_map(tmp_path, seed)
    starts, goals = free[:4], free[4:400]
    init = m.set_init(starts)
    single = np.array([m.set_init(tuple(s)).distances(goals) for s in starts])
    best = single.min(axis=0)
    got = init.distances(goals)
    assert np.array_equal(np.isfinite(got), np.isfinite(best))
    ok = np.isfinite(best)
    assert np.allclose(got[ok], best[ok], rtol=1e-12, atol=1e-12)
    results = init.get_goals(goals)
    for k, r in enumerate(results):
        if not ok[k]:
            assert not r.reachable and init.source_of(r) is None
            continue
        src = init.source_of(r)
        # the named source is a nearest one (ties: any of them) and the path begins there
        assert single[src, k] == pytest.approx(best[k], rel=1e-12, abs=1e-12)
        assert r.path[0].tolist() == starts[src].tolist()
        assert np.hypot(*np.diff(r.path, axis=0).T).sum() == pytest.approx(r.length)


def test_one_start_in_a_list_equals_the_single_init(tmp_path):
    m, free = _grid_map(tmp_path, 4)
    goals = free[1:200]
    a = m.set_init(tuple(free[0])).distances(goals)
    b = m.set_init([free[0]]).distances(goals)
    assert np.array_equal(a, b)


def test_cli_round_trip_names_the_source(tmp_path):
    m, free = _grid_map(tmp_path, 5)
    starts, goals = free[:3], free[3:40]
    args = [a for s in starts.tolist() for a in ("--start", repr(s[0]), repr(s[1]))]
    code, out, err = run_cli(
        "set-init", tmp_path / "g5.cdtmap", *args, "-o", tmp_path / "s.cdtinit", "--json"
    )
    assert code == 0, err
    assert json.loads(out)["sources"] == starts.tolist()
    loaded = cdt_cli.load_init(tmp_path / "s.cdtinit")
    assert np.array_equal(loaded.starts, starts)
    text = "".join(f"{x!r} {y!r}\n" for x, y in goals.tolist())
    code, out, err = run_cli(
        "get-goal", tmp_path / "s.cdtinit", "--goals", "-", "--format", "jsonl", stdin=text
    )
    assert code in (0, 3), err
    direct = m.set_init(starts)
    for row, r in zip(
        (json.loads(x) for x in out.splitlines()), direct.get_goals(goals), strict=True
    ):
        assert row["source"] == direct.source_of(r)
        if r.reachable:
            assert row["length"] == pytest.approx(r.length, rel=1e-12)
    code, out, _ = run_cli(
        "get-goal", tmp_path / "s.cdtinit", "--goals", "-", "--format", "csv", stdin=text
    )
    assert out.splitlines()[0].startswith("source,goal_x,goal_y")


def test_a_start_in_an_obstacle_is_refused(tmp_path):
    m, free = _grid_map(tmp_path, 6)
    blocked = next(
        (x + 0.5, y + 0.5)
        for y in range(30)
        for x in range(40)
        if m.locate([(x + 0.5, y + 0.5)])[0] < 0
    )
    with pytest.raises(cdt_cli.CdtError, match="start 1 .* inside an obstacle"):
        m.set_init([tuple(free[0]), blocked])
    snapped = m.set_init([tuple(free[0]), blocked], snap=True)
    assert m.locate(snapped.starts[1:])[0] >= 0


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda a: a.update(sources=a["sources"][::-1].copy()), "do not begin at start"),
        (lambda a: a.update(sources=a["sources"][:1].copy()), "another number of corners"),
        (lambda a: a.update(sources=np.full((3, 2), np.nan)), "not finite|begin at start"),
    ],
)
def test_damaged_sources_are_refused(tmp_path, change, message):
    m, free = _grid_map(tmp_path, 7)
    init = m.set_init(free[:3])
    init.save(tmp_path / "s.cdtinit")
    from cdt_cli.io import cdtinit

    doc = cdtinit.load_init(tmp_path / "s.cdtinit")
    arrays = {k: np.array(v) for k, v in doc.arrays.items()}
    change(arrays)
    cdtinit.save_init(
        tmp_path / "bad.cdtinit",
        arrays,
        map_id=m.map_id,
        params=doc.header["params"],
        meta=doc.meta,
    )
    with pytest.raises(cdt_cli.FileFormatError, match=message):
        cdt_cli.load_init(tmp_path / "bad.cdtinit")
