"""SetInit: the exact optimal encoding set of every cutline for one start point.

The paper (Algorithms 1-3) grows the encoding sets outward from the start's cutlines and
rewires them until no set changes, sampling each cutline every 2 pixels. Here the sets are
exact: the encoding set of cutline c is the lower envelope of pieces g(r) + |r - p| (see
``_envelope.pyx``), and the envelopes are filled by a Dijkstra over *roots* (the start,
then reflex corners, in order of their optimal distance g), compiled in ``_setinit.pyx``:

- settling root r gives every reflex corner of r's cells (its *fan*) a candidate distance at
  once, since a convex cell is visible from its own points;
- r then propagates visibility *windows* out of its fan: a window is an interval of a cutline
  seen from r; entering the next convex cell it projects onto that cell's other cutlines
  (the cone from r narrowing at every cutline), and every reflex corner inside the cone gets a
  candidate g(r) + |r - v| (decrease-key, parent r);
- at each cutline a window keeps only the part where r strictly improves that cutline's
  envelope and stops where nothing is left. This pruning is exact: a point beyond a pruned part
  is reached at least as well through the envelope there.

A window carries the exact interval it saw (stored in envelopes, so every stored piece is truly
visible from its root) and a slightly widened one used only to propagate, so that rounding at a
crossover can never lose a corner's only optimal candidate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from cdt_cli.budget import DEFAULT_MAX_PIECES, check_limit, pieces_error
from cdt_cli.errors import CdtError, point_text
from cdt_cli.geometry.tolerances import MIN_CONE_WIDTH, WINDOW_MARGIN
from cdt_cli.mesh.locate import Locator
from cdt_cli.mesh.topology import Topology
from cdt_cli.planning._setinit import propagate

# Window widening and the narrowest cone propagated (geometry/tolerances.py says why).
MARGIN = WINDOW_MARGIN
MIN_WIDTH = MIN_CONE_WIDTH


@dataclass
class CellGraph:
    """Per-cell adjacency of a topology as flat CSR arrays, for the compiled propagation
    (``cdt_cli/planning/_setinit.pyx``)."""

    xy: np.ndarray  # (V + 1, 2) corner coordinates; the last row is the start's
    reflex_ptr: np.ndarray  # cell -> its reflex corners
    reflex_ids: np.ndarray
    edge_ptr: np.ndarray  # cell -> its cutline edges
    edge_cut: np.ndarray
    edge_other: np.ndarray  # the cell across each such edge
    fan_ptr: np.ndarray  # corner -> the cells that contain it
    fan_cells: np.ndarray
    lines: np.ndarray  # (E, 7) per cutline: ax, ay, dx, dy, dx^2 + dy^2, bx, by

    @classmethod
    def build(cls, topo: Topology) -> CellGraph:
        counts = np.diff(topo.cell_ptr)
        cell_of = np.repeat(np.arange(topo.n_cells), counts)
        corner = topo.cell_corners.astype(np.int64)
        refl = topo.corner_reflex[corner]
        cut = topo.cell_edge_cutline.astype(np.int64)
        is_cut = cut >= 0
        cc = topo.cutline_cells.astype(np.int64)
        other = np.where(
            cc[cut[is_cut], 0] == cell_of[is_cut], cc[cut[is_cut], 1], cc[cut[is_cut], 0]
        )
        order = np.argsort(corner, kind="stable")
        a = topo.corners[topo.cutlines[:, 0]]
        b = topo.corners[topo.cutlines[:, 1]]
        d = b - a
        return cls(
            xy=np.vstack([topo.corners, np.zeros((1, 2))]),
            reflex_ptr=_ptr(cell_of[refl], topo.n_cells),
            reflex_ids=corner[refl],
            edge_ptr=_ptr(cell_of[is_cut], topo.n_cells),
            edge_cut=cut[is_cut],
            edge_other=other,
            fan_ptr=_ptr(corner[order], len(topo.corners)),
            fan_cells=cell_of[order].astype(np.int64),
            lines=np.column_stack([a, d, (d * d).sum(axis=1), b]),
        )


def _ptr(owner: np.ndarray, n: int) -> np.ndarray:
    """CSR pointers for items grouped (sorted) by ``owner`` in 0..n-1."""
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(ptr, owner + 1, 1)
    return np.cumsum(ptr)


@dataclass
class EncodingSets:
    """SetInit's result: root distances and parents, and every cutline's envelope.

    Root ids: 0..V-1 are the map's corners, V + k is start k (one start: V alone).
    """

    start: tuple[float, float]  # the first start
    start_cells: list[int]  # the cells holding the first start
    g: np.ndarray  # (V + K,) root distances (inf: not a root or unreached); g[V + k] = 0
    parent: np.ndarray  # (V + K,) parent root, -1 for the starts and for unreached
    piece_ptr: np.ndarray  # (E + 1,) cutline -> its envelope pieces
    piece_t: np.ndarray  # (P, 2) interval [t0, t1] of each piece on its cutline
    piece_root: np.ndarray  # (P,) root of each piece
    stats: dict = field(default_factory=dict)
    starts: np.ndarray | None = None  # (K, 2) every start, in order
    cells_of_starts: list[list[int]] | None = None  # the cells holding each start


def set_init(
    topo: Topology,
    graph: CellGraph,
    locator: Locator,
    start: tuple[float, float],
    *,
    max_pieces: int = DEFAULT_MAX_PIECES,
) -> EncodingSets:
    """Run SetInit from ``start`` (a free point of the map, in the topology's frame)."""
    return set_init_sources(topo, graph, locator, [start], max_pieces=max_pieces)


def set_init_sources(
    topo: Topology,
    graph: CellGraph,
    locator: Locator,
    starts,
    *,
    max_pieces: int = DEFAULT_MAX_PIECES,
) -> EncodingSets:
    """SetInit from several starts at once: a Dijkstra seeded with all of them (g = 0 each).

    Every envelope then holds the distance to the *nearest* start, and a root chain ends at
    the start it came from, so each answer names its source. A CdtError naming --max-pieces
    stops it once the envelopes hold more than ``max_pieces`` pieces.
    """
    max_pieces = check_limit(max_pieces, "--max-pieces")
    pts = np.asarray(starts, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0:
        raise CdtError("no start given")
    cells: list[list[int]] = []
    for sx, sy in pts.tolist():
        if not (math.isfinite(sx) and math.isfinite(sy)):
            raise CdtError(f"start ({sx}, {sy}) is not a finite point")
        found = locator.cells_at((sx, sy))
        if not found:
            raise CdtError(f"start {point_text((sx, sy))} is not in free space")
        cells.append(list(found))
    xy = np.vstack([graph.xy[:-1], pts])
    start_ptr = np.cumsum([0] + [len(c) for c in cells]).astype(np.int64)
    result = propagate(
        xy,
        start_ptr,
        np.asarray([c for cs in cells for c in cs], dtype=np.int64),
        graph.reflex_ptr,
        graph.reflex_ids,
        graph.edge_ptr,
        graph.edge_cut,
        graph.edge_other,
        graph.fan_ptr,
        graph.fan_cells,
        graph.lines,
        MARGIN,
        MIN_WIDTH,
        max_pieces,
    )
    if result is None:
        raise pieces_error(max_pieces)
    g, parent, piece_ptr, piece_t, piece_root, counts = result
    stats = {
        "roots_settled": int(counts[0]),
        "windows": int(counts[1]),
        "envelope_updates": int(counts[2]),
        "pieces": len(piece_root),
        "encodings": len(np.unique(piece_root)),
    }
    return EncodingSets(
        (float(pts[0, 0]), float(pts[0, 1])),
        cells[0],
        g,
        parent.astype(np.int32),
        piece_ptr,
        piece_t,
        piece_root.astype(np.int32),
        stats,
        pts,
        cells,
    )
