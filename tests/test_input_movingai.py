"""MovingAI .map grids: symbols, line endings, header errors, options that do not apply."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from cdt_cli.errors import CdtError
from cdt_cli.io.readers import read_source

ROWS = ["@@@@@@@", "@..G.T@", "@.S@@W@", "@....O@", "@@@@@@@"]


def text(rows=ROWS, newline="\n", header=None) -> bytes:
    header = header or ["type octile", f"height {len(rows)}", f"width {len(rows[0])}", "map"]
    return newline.join(header + rows).encode() + newline.encode()


def expected(rows=ROWS) -> np.ndarray:
    return np.array([[c not in ".GS" for c in row] for row in rows])


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_reads_grid(tmp_path, newline):
    path = tmp_path / "g.map"
    path.write_bytes(text(newline=newline))
    src = read_source(path)
    assert src.kind == "movingai" and src.frame.name == "pixel"
    assert src.free_space is None and src.params == {"frame": "pixel"}
    np.testing.assert_array_equal(src.occupied, expected())
    assert src.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


def test_crlf_and_lf_agree_on_a_random_grid(tmp_path):
    rng = np.random.default_rng(5)
    rows = ["".join(r) for r in rng.choice(list(".@TGSOW"), size=(40, 57))]
    masks = []
    for i, nl in enumerate(["\n", "\r\n"]):
        (tmp_path / f"{i}.map").write_bytes(text(rows, nl))
        masks.append(read_source(tmp_path / f"{i}.map").occupied)
    np.testing.assert_array_equal(masks[0], masks[1])
    np.testing.assert_array_equal(masks[0], expected(rows))


def test_detected_by_content(tmp_path):
    path = tmp_path / "grid.txt"
    path.write_bytes(text())
    np.testing.assert_array_equal(read_source(path).occupied, expected())


def test_no_final_newline_and_header_order(tmp_path):
    path = tmp_path / "g.map"
    header = ["type octile", f"width {len(ROWS[0])}", f"height {len(ROWS)}", "map"]
    path.write_bytes(text(header=header).rstrip(b"\n"))
    np.testing.assert_array_equal(read_source(path).occupied, expected())


@pytest.mark.parametrize(
    "content",
    [
        b"",
        b"type octile\nheight 2\nwidth 2\n..\n..\n",  # no "map" line
        b"height 2\nwidth 2\nmap\n..\n..\n",  # no type
        b"type octile\nheight two\nwidth 2\nmap\n..\n..\n",
        b"type octile\nheight 0\nwidth 2\nmap\n",
        b"type octile\nheight 3\nwidth 2\nmap\n..\n..\n",  # too few rows
        b"type octile\nheight 2\nwidth 3\nmap\n..\n...\n",  # short row
        b"type octile\nheight 2\nwidth 2\nmap\n..\n..\n..\n",  # extra row
        b"type octile\nheight 2 3\nwidth 2\nmap\n..\n..\n",
    ],
)
def test_malformed(tmp_path, content):
    path = tmp_path / "bad.map"
    path.write_bytes(content)
    with pytest.raises(CdtError) as e:
        read_source(path)
    assert "bad.map" in str(e.value) and "\n" not in str(e.value)


def test_no_free_cell(tmp_path):
    path = tmp_path / "full.map"
    path.write_bytes(text(["@@@", "TTT"]))
    with pytest.raises(CdtError, match="no free space"):
        read_source(path)


def test_all_free_is_a_valid_map(tmp_path):
    path = tmp_path / "open.map"
    path.write_bytes(text(["...", "..."]))
    assert not read_source(path).occupied.any()


@pytest.mark.parametrize(
    "kwargs",
    [dict(negate=True), dict(free_thresh=0.1), dict(frame="world"), dict(unknown="x")],
)
def test_options_that_do_not_apply(tmp_path, kwargs):
    path = tmp_path / "g.map"
    path.write_bytes(text())
    with pytest.raises(CdtError) as e:
        read_source(path, **kwargs)
    assert "g.map" in str(e.value)
