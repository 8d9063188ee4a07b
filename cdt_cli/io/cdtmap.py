"""The .cdtmap file: a Topology plus the header and meta that say where it came from.

A map file may come from anywhere, so ``load_map`` checks every index the planner will follow
before handing the topology out: a hostile file gives one FileFormatError, never an
IndexError deep inside a query.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cdt_cli.errors import MAX_MAGNITUDE, FileFormatError, bounded, shown
from cdt_cli.io.container import Document, read_document, write_document
from cdt_cli.mesh.topology import ARRAY_DTYPES, Topology
from cdt_cli.version import version

FORMAT = "cdtmap"
VERSION = 2  # 2: topology in the local frame, exact point location (no planes)
_TWO_D = ("corners", "cutlines", "cutline_cells")
SCHEMA: dict[str, tuple[str, int]] = {
    name: (dtype, 2 if name in _TWO_D else 1) for name, dtype in ARRAY_DTYPES.items()
}


# The point-location structure (cdt_cli.mesh.locate.Locator.arrays), stored beside the topology.
LOCATOR_SCHEMA: dict[str, tuple[str, int]] = {
    "loc_origin": ("<f8", 1),
    "loc_size": ("<f8", 1),
    "loc_shape": ("<i8", 1),
    "loc_bucket_ptr": ("<i8", 1),
    "loc_bucket_cells": ("<i4", 1),
}


def save_map(
    path: str | Path,
    topology: Topology,
    *,
    source_sha256: str,
    params: dict,
    meta: dict,
    locator_arrays: dict[str, np.ndarray] | None = None,
) -> None:
    """Write ``topology`` (and its point location, if given) as a .cdtmap file, atomically."""
    header = {
        "format": FORMAT,
        "version": VERSION,
        "created_by": f"cdt {version()}",
        "source_sha256": source_sha256,
        "params": params,
    }
    arrays = {**topology.arrays(), **(locator_arrays or {})}
    write_document(path, Document(header=header, arrays=arrays, meta=meta))


def load_map(path: str | Path) -> tuple[Topology, Document]:
    """Read and validate a .cdtmap file; the Document gives its header and meta."""
    doc = read_document(path, format=FORMAT, max_version=VERSION, schema=SCHEMA)
    if doc.header["version"] < VERSION:
        raise FileFormatError(
            f"{path}: made by an older cdt (cdtmap version {doc.header['version']}): "
            "rebuild it with cdt build-map"
        )
    topology = Topology.from_arrays(doc.arrays)
    try:
        validate_topology(topology)
    except ValueError as exc:
        raise FileFormatError(f"{path}: invalid topology ({exc})") from None
    return topology, doc


def check_map_meta(frame_numbers: tuple[float, ...], raster_shape: object) -> None:
    """The meta a map file carries beside its arrays, bounded: frame origin and scale within
    the supported magnitudes (a scale of 1e-320 would divide to inf), and the raster shape
    None or two positive whole numbers of at most MAX_RASTER_SIDE (it sizes pictures and
    distance fields)."""
    for v in frame_numbers:
        bounded(v, "frame value")
    if raster_shape is None:
        return
    if (
        not isinstance(raster_shape, list)
        or len(raster_shape) != 2
        or not all(
            isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= MAX_RASTER_SIDE
            for n in raster_shape
        )
    ):
        raise FileFormatError(f"raster_shape {shown(raster_shape, 60)} is not two sizes")


def check_map_extent(origin: tuple, scale: tuple, corners: np.ndarray) -> None:
    """The map's corners, in its own frame, within the supported magnitudes (corners times
    1e305 in a re-signed file would overflow every distance and picture size)."""
    local = float(np.abs(corners).max()) if corners.size else 0.0
    reach = max(abs(v) for v in origin) + max(abs(v) for v in scale) * local
    if not reach <= MAX_MAGNITUDE:
        raise FileFormatError(f"its corners reach {reach:.3g}, beyond {MAX_MAGNITUDE:g}")


#: Longest raster side a map file may declare (a 400-million-pixel raster is 20000 x 20000).
MAX_RASTER_SIDE = 1 << 24


def load_locator_arrays(
    path: str | Path, doc: Document, topology: Topology
) -> dict[str, np.ndarray] | None:
    """The stored point-location arrays, checked against the topology (None if absent)."""
    a = doc.arrays
    if not any(k in a for k in LOCATOR_SCHEMA):
        return None
    try:
        for key, (dtype, ndim) in LOCATOR_SCHEMA.items():
            _require(key in a, f"missing {key}")
            _require(a[key].dtype == np.dtype(dtype) and a[key].ndim == ndim, f"bad {key}")
        shape, size, ptr = a["loc_shape"], a["loc_size"], a["loc_bucket_ptr"]
        _require(len(shape) == 2 and shape.min() >= 1, "bad grid shape")
        _require(len(size) == 1 and np.isfinite(size).all() and size[0] > 0, "bad bucket size")
        _require(
            a["loc_origin"].shape == (2,) and np.isfinite(a["loc_origin"]).all(), "bad grid origin"
        )
        _require(len(ptr) == int(shape[0]) * int(shape[1]) + 1, "grid and pointers disagree")
        _check_csr("loc_bucket_ptr", ptr, a["loc_bucket_cells"], 0)
        _check_range("loc_bucket_cells", a["loc_bucket_cells"], 0, topology.n_cells)
    except ValueError as exc:
        raise FileFormatError(f"{path}: invalid point location ({exc})") from None
    return {k: a[k] for k in LOCATOR_SCHEMA}


def _require(ok: bool | np.bool_, message: str) -> None:
    if not ok:
        raise ValueError(message)


def _check_range(name: str, a: np.ndarray, low: int, high: int) -> None:
    """Every entry of ``a`` in [low, high)."""
    _require(a.size == 0 or (a.min() >= low and a.max() < high), f"{name} out of range")


def _check_csr(name: str, ptr: np.ndarray, items: np.ndarray, min_len: int) -> None:
    """CSR pointers start at 0, grow by at least ``min_len`` and end at the item count."""
    _require(len(ptr) >= 1 and ptr[0] == 0, f"{name} must start at 0")
    _require(ptr[-1] == len(items), f"{name} must end at {len(items)}")
    _require(bool(np.all(np.diff(ptr) >= min_len)), f"{name} must grow by >= {min_len}")


def validate_topology(t: Topology) -> None:
    """Raise ValueError naming the first structural problem of ``t`` (shapes, index ranges,
    CSR pointers, cell/cutline consistency, finite coordinates); geometry is not judged."""
    _check_csr("ring_ptr", t.ring_ptr, t.ring_corners, 3)
    _check_csr("cell_ptr", t.cell_ptr, t.cell_corners, 3)
    n_corners, n_rings, n_cells = len(t.corners), len(t.ring_ptr) - 1, len(t.cell_ptr) - 1
    n_cut, n_comp = len(t.cutlines), len(t.component_holes)
    shapes = {
        "corners": (n_corners, 2),
        "corner_reflex": (n_corners,),
        "ring_component": (n_rings,),
        "ring_is_hole": (n_rings,),
        "cell_edge_cutline": (len(t.cell_corners),),
        "cutlines": (n_cut, 2),
        "cutline_cells": (n_cut, 2),
        "cell_component": (n_cells,),
        "bounds": (4,),
    }
    for name, shape in shapes.items():
        _require(getattr(t, name).shape == shape, f"{name} must have shape {shape}")
    _require(bool(np.isfinite(t.corners).all()), "corners must be finite")
    _require(bool(np.isfinite(t.bounds).all()), "bounds must be finite")
    _require(t.bounds[0] <= t.bounds[2] and t.bounds[1] <= t.bounds[3], "bounds are inverted")
    _check_range("ring_corners", t.ring_corners, 0, n_corners)
    _check_range("cell_corners", t.cell_corners, 0, n_corners)
    _check_range("cutlines", t.cutlines, 0, n_corners)
    _check_range("ring_component", t.ring_component, 0, n_comp)
    _check_range("cell_component", t.cell_component, 0, n_comp)
    _check_range("cell_edge_cutline", t.cell_edge_cutline, -1, n_cut)
    _check_range("cutline_cells", t.cutline_cells, 0, n_cells)
    _require(bool(np.all(t.component_holes >= 0)), "component_holes must be >= 0")
    _check_cutline_edges(t)


def _check_cutline_edges(t: Topology) -> None:
    """Each cutline is an edge of exactly its two (distinct) cells, with matching end points."""
    edge_cutline = t.cell_edge_cutline
    slots = np.flatnonzero(edge_cutline >= 0)
    _require(
        bool(np.all(np.bincount(edge_cutline[slots], minlength=t.n_cutlines) == 2)),
        "every cutline must be an edge of exactly two cells",
    )
    if slots.size == 0:
        return
    slots = slots[np.argsort(edge_cutline[slots], kind="stable")].reshape(-1, 2)
    edge_cell = np.repeat(np.arange(t.n_cells), np.diff(t.cell_ptr))
    _require(
        bool(np.array_equal(np.sort(edge_cell[slots], axis=1), np.sort(t.cutline_cells, axis=1))),
        "cutline_cells disagree with cell_edge_cutline",
    )
    _require(
        bool(np.all(t.cutline_cells[:, 0] != t.cutline_cells[:, 1])),
        "cutline joins a cell to itself",
    )
    nxt = t.cell_edge_next()
    starts = t.corners[t.cell_corners[slots]]  # (E, 2 sides, 2 xy)
    ends = t.corners[t.cell_corners[nxt[slots]]]
    ca, cb = t.corners[t.cutlines[:, 0]], t.corners[t.cutlines[:, 1]]
    for side in range(2):
        s, e = starts[:, side], ends[:, side]
        same = np.all(s == ca, axis=1) & np.all(e == cb, axis=1)
        flipped = np.all(s == cb, axis=1) & np.all(e == ca, axis=1)
        _require(bool(np.all(same | flipped)), "a cell edge does not match its cutline's ends")
