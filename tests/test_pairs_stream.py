"""cdt pairs as a stream: --method auto, setinit and p2p print the same bytes; a .scen made for
another map is refused (exit 2) unless --force; -o FILE holds what stdout would; memory stays
flat as the number of pairs grows (traced allocations, not time)."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from cli_run import error_line, run_cli
from movingai_scen import load_cases

import cdt_cli
from cdt_cli.cli import pairs as pairs_cli

DATA = Path(__file__).parent / "data" / "movingai-polyanya"


@pytest.fixture(scope="module")
def den(tmp_path_factory):
    d = tmp_path_factory.mktemp("stream")
    m = cdt_cli.build_map(DATA / "dao" / "den403d.map", simplify=0)
    m.save(d / "den.cdtmap")
    return d, m


def test_auto_setinit_and_p2p_print_the_same_bytes(den):
    d, _ = den
    scen = DATA / "dao" / "den403d.map.scen"
    outs = {}
    for method in ("auto", "setinit", "p2p"):
        for fmt in ("csv", "jsonl"):
            code, out, err = run_cli(
                "pairs", d / "den.cdtmap", "--scen", scen, "--jobs", "1", "--method", method,
                "--format", fmt,
            )  # fmt: skip
            assert code in (0, 3), err
            outs[method, fmt] = out
    for fmt in ("csv", "jsonl"):
        assert outs["auto", fmt] == outs["setinit", fmt] == outs["p2p", fmt]
    assert len(outs["auto", "jsonl"].splitlines()) > 200


def _scen_line(name: str, w: int, h: int) -> str:
    return f"version 1\n0\t{name}\t{w}\t{h}\t1\t23\t3\t25\t2.82843\n"


def test_a_scen_for_another_map_is_refused_unless_forced(den, tmp_path):
    d, m = den
    h, w = m.meta["raster_shape"]
    cases = {
        "name": _scen_line("maps/dao/lak519d.map", w, h),
        "size": _scen_line("maps/dao/den403d.map", w + 1, h),
    }
    for what, text in cases.items():
        scen = tmp_path / f"{what}.scen"
        scen.write_text(text)
        code, out, err = run_cli("pairs", d / "den.cdtmap", "--scen", scen, "--jobs", "1")
        line = error_line(code, err)
        assert out == "" and "--force" in line, what
        assert ("lak519d.map" in line) if what == "name" else (f"{w + 1}x{h}" in line)
        code, out, err = run_cli(
            "pairs", d / "den.cdtmap", "--scen", scen, "--jobs", "1", "--force"
        )
        assert code == 0 and len(out.splitlines()) == 1, err
    scen = tmp_path / "ok.scen"
    scen.write_text(_scen_line("maps/dao/den403d.map", w, h))
    code, out, _ = run_cli("pairs", d / "den.cdtmap", "--scen", scen, "--jobs", "1")
    assert code == 0 and out.count("\n") == 1


def test_a_start_over_max_pieces_fails_its_rows_with_exit_2(den, tmp_path):
    # one start with many goals (a SetInit, over the budget), three with one each (searched):
    # the budget is no fault of a goal's, so the exit is 2, not 4, and its reason said once
    d, _ = den
    _, cases = load_cases(DATA / "dao" / "den403d.map")
    start = cases[0][0]
    lines = [f"{start[0]},{start[1]},{g[0]},{g[1]}" for _, g, _ in cases[:40]]
    lines += [f"{s[0]},{s[1]},{g[0]},{g[1]}" for s, g, _ in cases[-3:]]
    pairs = tmp_path / "pairs.csv"
    pairs.write_text("\n".join(lines) + "\n")
    args = ("pairs", d / "den.cdtmap", "--pairs", pairs, "--jobs", "1", "--format", "jsonl")
    code, out, err = run_cli(*args, "--max-pieces", "5")
    got = [json.loads(x) for x in out.splitlines()]
    assert code == 2 and len(got) == len(lines), err
    assert err.count("--max-pieces 5") == 1, err
    assert all("--max-pieces 5" in r["error"] for r in got[:40])
    code, out, err = run_cli(*args)
    want = [json.loads(x) for x in out.splitlines()]
    assert code in (0, 3) and got[40:] == want[40:], err
    assert all(r.get("error") is None for r in want)


def test_output_file_holds_what_stdout_would(den, tmp_path):
    d, _ = den
    scen = DATA / "dao" / "den403d.map.scen"
    args = ("pairs", d / "den.cdtmap", "--scen", scen, "--jobs", "1", "--format", "csv")
    code, want, _ = run_cli(*args)
    code2, out, _ = run_cli(*args, "-o", tmp_path / "rows.csv")
    assert code2 == code and out == ""
    assert (tmp_path / "rows.csv").read_text() == want
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def _traced_peak(d: Path, n: int, tmp_path: Path) -> int:
    """Peak traced bytes of one `cdt pairs` run over ``n`` pairs written to a file."""
    rng = np.random.default_rng(n)
    pts = rng.integers(5, 20, size=(n, 4)) + np.array([0, 20, 0, 20])
    src = tmp_path / f"{n}.txt"
    src.write_text("".join(f"{a},{b},{c},{e}\n" for a, b, c, e in pts.tolist()))
    tracemalloc.start()
    try:
        code, _, err = run_cli(
            "pairs", d / "den.cdtmap", "--pairs", src, "--jobs", "1", "-o", tmp_path / "o.jsonl"
        )
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert code in (0, 3, 4), err
    assert (tmp_path / "o.jsonl").read_text().count("\n") == n
    return peak


def test_memory_stays_flat_as_pairs_grow(den, tmp_path, monkeypatch):
    d, _ = den
    monkeypatch.setattr(pairs_cli, "CHUNK", 200)
    small = _traced_peak(d, 1000, tmp_path)
    large = _traced_peak(d, 4000, tmp_path)
    # rows held all at once would make the peak about 4x; chunks keep it about the same
    assert large < 1.5 * small, (small, large)
