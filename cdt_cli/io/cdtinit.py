"""The .cdtinit file: SetInit's result for one start, tied to the map it was made on.

It holds the root distances and parents, every cutline's envelope (the exact encoding sets)
and the per-cell candidate arrays GetGoal evaluates, so a query process only loads arrays.
The map is referenced by path and by its content id; a mismatch is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cdt_cli.errors import FileFormatError
from cdt_cli.io.container import Document, read_document, write_document
from cdt_cli.version import version

FORMAT = "cdtinit"
VERSION = 1
SCHEMA: dict[str, tuple[str, int]] = {
    "start": ("<f8", 1),
    "start_cells": ("<i4", 1),
    "g": ("<f8", 1),
    "parent": ("<i4", 1),
    "piece_ptr": ("<i8", 1),
    "piece_t": ("<f8", 2),
    "piece_root": ("<i4", 1),
    "cand_ptr": ("<i8", 1),
    "cand_table": ("<f8", 2),
    "cand_root": ("<i4", 1),
}
# Written only when present: an init from several starts keeps all of them (root V + k).
OPTIONAL: dict[str, tuple[str, int]] = {"sources": ("<f8", 2)}


def save_init(
    path: str | Path, arrays: dict[str, np.ndarray], *, map_id: str, params: dict, meta: dict
) -> None:
    """Write an init file atomically."""
    doc = Document(
        header={
            "format": FORMAT,
            "version": VERSION,
            "created_by": f"cdt {version()}",
            "source_sha256": map_id,
            "params": params,
        },
        arrays={
            k: np.ascontiguousarray(arrays[k], dtype=kind[0])
            for k, kind in {**SCHEMA, **OPTIONAL}.items()
            if k in arrays
        },
        meta=meta,
    )
    write_document(path, doc)


def load_init(path: str | Path) -> Document:
    """Read an init file and check its structure (indices are checked against the map later)."""
    doc = read_document(path, format=FORMAT, max_version=VERSION, schema=SCHEMA)
    _check(doc, Path(path).name, [])
    return doc


def check_against_map(
    doc: Document, name: str, n_corners: int, n_cells: int, n_cutlines: int
) -> None:
    """Refuse an init file whose indices do not fit the map it is used with, or whose
    shortest-path tree is not one (checked here, where the number of sources is known)."""
    a = doc.arrays
    _check(
        doc,
        name,
        [
            (
                len(a["g"]) == n_corners + len(a.get("sources", [0])),
                "made for a map with another number of corners",
            ),
            (len(a["cand_ptr"]) == n_cells + 1, "made for a map with other cells"),
            (_in_range(a["start_cells"], 0, n_cells), "start cell out of range"),
            (len(a["piece_ptr"]) == n_cutlines + 1, "made for a map with other cutlines"),
        ],
    )
    message = _tree_fault(a["g"], a["parent"], len(a["g"]) - n_corners)
    if message:
        raise FileFormatError(f"{name}: corrupt init file: {message}")


def _check(doc: Document, name: str, extra: list[tuple[bool, str]]) -> None:
    a = doc.arrays
    n_roots = len(a["g"])
    src = a.get("sources", a["start"][None])
    src_ok = src.dtype == np.float64 and src.ndim == 2 and src.shape[1] == 2 and len(src) >= 1
    checks = [
        (a["start"].shape == (2,), "start is not a point"),
        (np.isfinite(a["start"]).all(), "start is not finite"),
        (src_ok, "sources are not (K, 2) points"),
        (src_ok and np.array_equal(src[0], a["start"]), "sources do not begin at start"),
        (src_ok and np.isfinite(src).all(), "a source is not finite"),
        (len(a["parent"]) == n_roots, "parent and g differ in length"),
        (a["piece_t"].shape[1:] == (2,), "piece intervals are not pairs"),
        (a["cand_table"].shape[1:] == (7,), "candidate rows are not 7 wide"),
        (len(a["piece_root"]) == len(a["piece_t"]), "piece arrays differ in length"),
        (len(a["cand_root"]) == len(a["cand_table"]), "candidate arrays differ in length"),
        (_csr_ok(a["piece_ptr"], len(a["piece_t"])), "piece pointers are corrupt"),
        (_csr_ok(a["cand_ptr"], len(a["cand_table"])), "candidate pointers are corrupt"),
        (_in_range(a["parent"], -1, n_roots), "parent index out of range"),
        (_in_range(a["piece_root"], 0, n_roots), "piece root out of range"),
        (_in_range(a["cand_root"], 0, n_roots), "candidate root out of range"),
        (not np.isnan(a["cand_table"]).any(), "candidate table holds NaN"),
    ]
    for ok, message in checks + extra:
        if not ok:
            raise FileFormatError(f"{name}: corrupt init file: {message}")


def _tree_fault(g: np.ndarray, parent: np.ndarray, n_sources: int) -> str | None:
    """What is wrong with the shortest-path tree (``parent`` links, root distances ``g``), or
    None. Checked once at load so that every walk up ``parent`` (a path's waypoints) ends:
    the links must be acyclic, a root's distance at least its parent's, a source (the last
    ``n_sources`` roots) at distance 0 with no parent, any other parentless root unreached."""
    n = len(g)
    linked = parent >= 0
    tops = ~linked
    tops[n - n_sources :] = False
    if np.isnan(g).any() or (g < 0).any():
        return "a root distance is negative or NaN"
    if (g[n - n_sources :] != 0).any() or linked[n - n_sources :].any():
        return "a source has a parent or a distance"
    if not np.isinf(g[tops]).all():
        return "a reached root has no parent"
    if not (g[linked] >= g[parent[linked]]).all() or np.isinf(g[linked]).any():
        return "a root is nearer than its parent"
    # pointer doubling: after k rounds every root points 2**k links up (n = above the tree),
    # so a chain of n links ends in ceil(log2(n + 1)) rounds unless it is a cycle
    up = np.where(linked, parent, n).astype(np.int64)
    up = np.append(up, n)
    for _ in range(max(1, int(n).bit_length())):
        up = up[up]
    if (up[:n] != n).any():
        return "the parent links form a cycle"
    return None


def _csr_ok(ptr: np.ndarray, n: int) -> bool:
    return len(ptr) >= 1 and ptr[0] == 0 and ptr[-1] == n and bool((np.diff(ptr) >= 0).all())


def _in_range(a: np.ndarray, low: int, high: int) -> bool:
    return len(a) == 0 or (int(a.min()) >= low and int(a.max()) < high)
