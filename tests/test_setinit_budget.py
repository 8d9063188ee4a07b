"""SetInit's pieces budget (``--max-pieces``, ``Map.set_init(max_pieces=)``): an init whose
envelopes grow past it stops with a one-line error naming the option, and a budget it fits in
changes nothing."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_run import error_line, run_cli
from scale_maps import star_geojson, write_json

import cdt_cli
from cdt_cli.errors import CdtError

START = (1.0, 1.0)


@pytest.fixture(scope="module")
def star(tmp_path_factory):
    """A 400-vertex star (a fan dissection: many pieces for its size), its map file, and the
    pieces of an unbounded init."""
    folder = tmp_path_factory.mktemp("budget")
    m = cdt_cli.build_map(write_json(star_geojson(400), folder / "star.geojson"))
    m.save(folder / "star.cdtmap")
    return m, folder / "star.cdtmap", m.set_init(START).stats["pieces"]


def test_budget_it_fits_in_changes_nothing(star):
    m, _, pieces = star
    full = m.set_init(START)
    bounded = m.set_init(START, max_pieces=2 * pieces)
    assert full.arrays.keys() == bounded.arrays.keys()
    for k, a in full.arrays.items():
        assert np.array_equal(a, bounded.arrays[k]) and a.dtype == bounded.arrays[k].dtype, k


@pytest.mark.parametrize("sources", [1, 2])
def test_api_stops_at_the_budget(star, sources):
    m, _, _ = star
    start = START if sources == 1 else [START, (999.0, 999.0)]
    pieces = m.set_init(start).stats["pieces"]
    with pytest.raises(CdtError, match="--max-pieces"):
        m.set_init(start, max_pieces=pieces // 2)


def test_cli_stops_at_the_budget_with_one_line(star, tmp_path):
    _, path, pieces = star
    out = tmp_path / "i.cdtinit"
    code, _, err = run_cli(
        "set-init", path, "--start", "1", "1", "-o", out, "--max-pieces", pieces // 2
    )
    line = error_line(code, err)
    assert "--max-pieces" in line and f"{pieces // 2:,}" in line
    assert not out.exists()


@pytest.mark.parametrize("value", ["0", "-3", "x", "1.5"])
def test_cli_refuses_a_bad_budget(star, tmp_path, value):
    _, path, _ = star
    code, _, err = run_cli(
        "set-init", path, "--start", "1", "1", "-o", tmp_path / "i.cdtinit", "--max-pieces", value
    )
    assert "max-pieces" in error_line(code, err)


@pytest.mark.parametrize("value", [0, -1, 2.5, True, "10"])
def test_api_refuses_a_bad_budget(star, value):
    m, _, _ = star
    with pytest.raises(CdtError, match="--max-pieces"):
        m.set_init(START, max_pieces=value)


def test_plan_takes_the_budget_set_init_names(star, tmp_path):
    # plan runs SetInit for two goals: the error's advice (--max-pieces) must be an option of it
    _, path, pieces = star
    source = path.with_name("star.geojson")
    goals = ("--goal", "999", "999", "--goal", "500", "990")
    base = ("plan", source, "--start", "1", "1", *goals, "--cache-dir", tmp_path / "cache")
    code, _, err = run_cli(*base, "-q", "--max-pieces", pieces // 2)
    line = error_line(code, err)
    assert "--max-pieces" in line and f"{pieces // 2:,}" in line
    code, out, err = run_cli(*base, "--max-pieces", 2 * pieces)
    assert code == 0, err
    assert out.count("length") == 2


def test_pairs_take_the_budget_for_their_setinits(star, tmp_path):
    m, path, pieces = star
    goals = [(999.0, 999.0), (500.0, 990.0)]
    over = m.pairs([START] * 2, goals, jobs=1, method="setinit", max_pieces=pieces // 2)
    assert all(not r.reachable and "--max-pieces" in r.error for r in over)
    within = m.pairs([START] * 2, goals, jobs=1, method="setinit", max_pieces=2 * pieces)
    assert [r.length for r in within] == [r.length for r in m.pairs([START] * 2, goals, jobs=1)]
    rows = tmp_path / "pairs.txt"
    rows.write_text("".join(f"1,1,{x},{y}\n" for x, y in goals))
    base = ("pairs", path, "--pairs", rows, "--method", "setinit", "--format", "json")
    code, out, _ = run_cli(*base, "--max-pieces", pieces // 2)
    assert code != 0 and all("--max-pieces" in r["error"] for r in json.loads(out))
    code, out, err = run_cli(*base, "--max-pieces", 0)
    assert "max-pieces" in error_line(code, err)
