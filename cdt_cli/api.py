"""The Python API: ``build_map`` -> ``Map``; ``Map.set_init`` -> ``Init``; ``Init.get_goal``.

    m = cdt_cli.build_map("maps/cluttered.png")
    init = m.set_init((120, 80))
    r = init.get_goal((900, 870))
    r.length, r.path            # float, (N, 2) array from the start to the goal
    init.distances(goals)        # (N,) lengths, inf where unreachable

Importing this module (and loading files) needs numpy and msgpack only; building a map
imports the geometry libraries on demand.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cdt_cli.budget import DEFAULT_MAX_PIECES, DEFAULT_MAX_VERTICES
from cdt_cli.errors import CdtError, FileFormatError, point_text
from cdt_cli.geometry.frame import Frame
from cdt_cli.io import cdtinit
from cdt_cli.io.cdtmap import check_map_extent, check_map_meta, load_locator_arrays
from cdt_cli.io.cdtmap import load_map as _load_map_file
from cdt_cli.io.cdtmap import save_map as _save_map_file
from cdt_cli.io.readers import DEFAULT_MAX_PIXELS
from cdt_cli.mesh.locate import Locator
from cdt_cli.mesh.topology import Topology
from cdt_cli.planning._getgoal import GoalEvaluator, GoalTracer, UserResults
from cdt_cli.planning._getgoal import get_goal as _get_goal
from cdt_cli.planning.getgoal import Candidates, build_candidates, root_sides, trace_path
from cdt_cli.planning.landmarks import LANDMARKS
from cdt_cli.planning.result import FOUND, GOAL_NOT_FREE, START_NOT_FREE, UNREACHABLE, GoalResult


@dataclass
class Paths:
    """``Map.paths``'s answers (one entry per pair) and ``Init.paths``'s (one per goal), as
    arrays (map frame)."""

    length: np.ndarray  # (N,) inf where not answered
    status: np.ndarray  # (N,) int8: 0 found, 1 unreachable, 2 start not free, 3 goal not free
    reachable: np.ndarray  # (N,) bool
    path_ptr: np.ndarray  # (N + 1,) pair i's waypoints are path_xy[path_ptr[i]:path_ptr[i + 1]]
    path_xy: np.ndarray  # (M, 2)

    def path(self, i: int) -> np.ndarray | None:
        """Pair i's waypoints (None when it has no path)."""
        return self.path_xy[self.path_ptr[i] : self.path_ptr[i + 1]] if self.reachable[i] else None


def _map_id(topo: Topology) -> str:
    h = hashlib.sha256()
    for name, a in sorted(topo.arrays().items()):
        h.update(name.encode())
        h.update(a.tobytes())
    return h.hexdigest()


@dataclass(eq=False)
class Map:
    """A built (or loaded) map: the topology graph and its point location.

    The topology is stored in a local frame (a raster's pixel frame; a GeoJSON map translated
    and scaled by a power of two); ``frame`` maps it to the map's own coordinates, in which
    every public method takes and returns points and lengths.
    """

    topology: Topology
    frame: Frame  # local frame -> the map's frame
    meta: dict = field(default_factory=dict)
    file: str | None = None  # the .cdtmap it was saved to or loaded from
    _locator: Locator | None = None
    _graph: object | None = None
    _p2p: object | None = None

    def __getstate__(self) -> dict:
        """What another process (a Dask worker) needs: topology, frame, meta and the point
        location (its arrays; its compiled kernel is rebuilt on unpickling). The compiled
        graphs of SetInit and of homotopy, and the point-to-point search's workspace, are
        caches, rebuilt there on first use."""
        state = {**self.__dict__, "_graph": None, "_p2p": None}
        state.pop("_homotopy_graph", None)
        state.pop("_homotopy_cells", None)
        return state

    @property
    def locator(self) -> Locator:
        if self._locator is None:
            self._locator = Locator.build(self.topology)
        return self._locator

    @property
    def crs(self):
        """The map's CRS (``cdt_cli.io.crs.MapCrs``), or None for plane coordinates."""
        if self.meta.get("crs") is None:
            return None
        from cdt_cli.io.crs import map_crs

        return map_crs(self.meta["crs"])

    @property
    def _projection(self):
        """The map's CRS when it is geographic (planned in a local projection), else None."""
        if "planning" not in (self.meta.get("crs") or {}):
            return None
        return self.crs

    def to_local(self, points) -> np.ndarray:
        """Map-frame points (N, 2) -> the local frame the topology is stored and planned in."""
        proj = self._projection
        return self.frame.to_pixel(points if proj is None else proj.forward(points))

    def to_user(self, points) -> np.ndarray:
        """Local-frame points (N, 2) (topology coordinates) -> the map's frame."""
        proj = self._projection
        return (
            self.frame.to_frame(points)
            if proj is None
            else proj.inverse(self.frame.to_frame(points))
        )

    def point_to_local(self, x: float, y: float) -> tuple[float, float]:
        """``to_local`` of one point (in plain Python where the map has no projection)."""
        if self._projection is None:
            return self.frame.point_to_pixel(x, y)
        lx, ly = self.to_local(np.array([x, y], np.float64)).tolist()
        return lx, ly

    @property
    def unit(self) -> float:
        """Map-frame length of one local unit (lengths are planned locally, then scaled)."""
        return abs(self.frame.scale[0])

    @property
    def units(self) -> str:
        """What the map's lengths are in: "px", "m", a projected CRS's unit, or "map units"."""
        if self.crs is not None:
            return self.crs.unit
        return {"world": "m", "geojson": "map units"}.get(self.frame.name, "px")

    @property
    def user_bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the map domain in the map's frame (of its vertices, for
        a map planned in a projection, where a box does not stay a box)."""
        if self._projection is not None:
            b = self.to_user(self.topology.corners)
        else:
            b = self.to_user(np.asarray(self.topology.bounds, np.float64).reshape(2, 2))
        lo, hi = b.min(axis=0), b.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @property
    def map_id(self) -> str:
        if "map_id" not in self.meta:
            self.meta["map_id"] = _map_id(self.topology)
        return self.meta["map_id"]

    def save(self, path: str | os.PathLike) -> None:
        """Write the .cdtmap file atomically."""
        meta = {**self.meta, "map_id": self.map_id, "frame": self.frame.to_dict()}
        _save_map_file(
            path,
            self.topology,
            source_sha256=meta.get("source", {}).get("sha256", ""),
            params=meta.get("params", {}),
            meta=meta,
            locator_arrays=self.locator.arrays(),
        )
        self.file = str(path)

    def locate(self, points) -> np.ndarray:
        """Cell of each map-frame point (-1: in an obstacle or outside the map)."""
        return self.locate_local(self.to_local(_points(points)))

    def locate_local(self, pts: np.ndarray) -> np.ndarray:
        """Cell of each local-frame point (-1: in an obstacle or outside the map)."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        return self.locator.locate(pts)

    def snap(self, point: tuple[float, float]) -> tuple[float, float]:
        """The nearest point of the free space (itself when already free), map frame.

        The nearest boundary point is moved toward the interior of the cell whose wall it lies on
        by the least power of two that keeps it free after rounding to the map's frame, so a
        snapped point is always free. (The computed nearest point may round off the wall to the
        obstacle's side, so its cell is the wall's, not the one found at the point.)
        """
        p = self.to_local(np.asarray(point, dtype=np.float64)[None])[0]
        if self.locate_local(p[None])[0] >= 0:
            return float(point[0]), float(point[1])
        t = self.topology
        ring_next = t.ring_corners[t.ring_edge_next()]
        a, b = t.corners[t.ring_corners], t.corners[ring_next]
        d = b - a
        dd = np.where((d * d).sum(axis=1) > 0, (d * d).sum(axis=1), 1.0)
        s = np.clip(((p - a) * d).sum(axis=1) / dd, 0.0, 1.0)
        q = a + s[:, None] * d
        i = int(np.argmin(np.hypot(*(q - p).T)))
        q = q[i]
        # the cell with this wall: free space is on the left of rings and of cells alike, so
        # the cell edge runs from the ring edge's first corner to its second
        wall = (t.cell_corners == t.ring_corners[i]) & (
            t.cell_corners[t.cell_edge_next()] == ring_next[i]
        )
        slot = int(np.flatnonzero(wall)[0])
        centre = t.cell_polygon(int(np.searchsorted(t.cell_ptr, slot, side="right")) - 1)
        centre = centre.mean(axis=0)
        for k in range(60, -1, -1):
            x, y = self.to_user(q + (centre - q) * 2.0**-k)
            if self.locate([(x, y)])[0] >= 0:
                return float(x), float(y)
        raise CdtError(f"no free point found near {point_text(point)}")

    def describe_point(self, point: tuple[float, float]) -> str | None:
        """Why a point is not free ("outside the map", "inside an obstacle"), or None."""
        x, y = point
        if not (math.isfinite(x) and math.isfinite(y)):
            return "not a finite point"
        if self.locate([point])[0] >= 0:
            return None
        xmin, ymin, xmax, ymax = self.user_bounds
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return (
                f"outside the map (x in [{xmin:.12g}, {xmax:.12g}], "
                f"y in [{ymin:.12g}, {ymax:.12g}])"
            )
        return "inside an obstacle"

    def _checked_goals(self, goals, snap: bool):
        """(points, as given, local points, {row: error}) of (N, 2) goals: a goal outside the
        free space is snapped (``snap``) or named with why it is not answered."""
        pts = _points(goals)
        given = pts.copy()
        cells = self.locate(pts)
        local = self.to_local(pts)
        errors: dict[int, str] = {}
        for i in np.flatnonzero(cells < 0).tolist():
            why = self.describe_point((float(pts[i, 0]), float(pts[i, 1])))
            if why is None:
                continue
            if snap and why != "not a finite point":
                pts[i] = self.snap((float(pts[i, 0]), float(pts[i, 1])))
                local[i] = self.to_local(pts[i])
            else:
                errors[i] = f"goal {point_text(pts[i])} is {why}"
        return pts, given, local, errors

    @property
    def point_to_point(self):
        """The point-to-point search's workspace on this map (planning/point_to_point.py)."""
        if self._p2p is None:
            from cdt_cli.planning.point_to_point import PointToPoint
            from cdt_cli.planning.setinit import CellGraph

            if self._graph is None:
                self._graph = CellGraph.build(self.topology)
            frame = None if self._projection is not None else self.frame
            results = UserResults(frame, self.unit, GoalResult)
            self._p2p = PointToPoint(
                self.topology, self._graph, self.locator, results, self._landmark
            )
        return self._p2p

    def use_landmarks(self, k: int = LANDMARKS, *, after: int | None = None) -> None:
        """Give the point-to-point search k landmarks now (one SetInit each; 0: none), rather
        than after LANDMARK_QUERIES queries (``planning/landmarks.py``), read by a query from
        its ``after``-th settled root on (default LANDMARKS_AFTER). Answers do not change; a
        long query settles fewer roots."""
        self.point_to_point.use_landmarks(k, *([] if after is None else [after]))

    def _landmark(self, local) -> tuple[np.ndarray, GoalEvaluator]:
        """A landmark's SetInit from a local point (``PointToPoint``'s ``solve``)."""
        init = self._init_local(local, None, None, DEFAULT_MAX_PIECES)
        return init.arrays["g"], init.planner

    def _free_start(self, start, snap: bool) -> tuple[tuple[float, float], list | None]:
        """The start (snapped when asked), and where it was given when snapping moved it."""
        start = _point(start, "start")
        why = self.describe_point(start)
        if why is None:
            return start, None
        if not snap or why == "not a finite point":
            raise CdtError(f"start {point_text(start)} is {why}")
        return self.snap(start), list(start)

    def path(self, start, goal, *, snap: bool = False) -> GoalResult:
        """The optimal path from ``start`` to one ``goal`` by the point-to-point search (no
        SetInit): the same answer as ``set_init(start).get_goal(goal)``."""
        if not snap:  # two points of two numbers, both free: one compiled call
            r = self.point_to_point.answer(start, goal)
            if r is not None:
                return r
        return self._path_checked(start, goal, snap=snap)

    def _path_checked(self, start, goal, *, snap: bool) -> GoalResult:
        """``path`` with every check: the points parsed, errors and snapping."""
        if snap:
            return self.path_results(start, [_point(goal, "goal")], snap=snap)[0]
        start, goal = _point(start, "start"), _point(goal, "goal")
        a = self.point_to_point.query(self.point_to_local(*start), self.point_to_local(*goal))
        if a.status == START_NOT_FREE:
            self._free_start(start, False)  # raises, saying why
        if a.status == GOAL_NOT_FREE:
            why = self.describe_point(goal)
            return GoalResult(goal, False, math.inf, None, f"goal {point_text(goal)} is {why}")
        if a.status != FOUND:
            return GoalResult(goal, False, math.inf, None)
        path = _user_path(self, goal, a.path)
        return GoalResult(goal, True, a.length * self.unit, path, None, None, a.path)

    def path_results(self, start, goals, *, snap: bool = False) -> list[GoalResult]:
        """``path`` from one start to each of (N, 2) goals, as ``Init.get_goals`` answers."""
        start, _ = self._free_start(start, snap)
        pts = _points(goals)
        return self.pair_results(np.repeat([start], len(pts), axis=0), pts, snap=snap)

    def pair_results(self, starts, goals, *, snap: bool = False) -> list[GoalResult]:
        """``path`` for each pair (starts[i], goals[i]) of (N, 2) arrays, checked in one
        vectorised pass; a start that is not free fails its own row (``error`` says why)."""
        s_user = _points(starts)
        s_local = self.to_local(s_user).tolist()
        s_free = self.locate(s_user) >= 0
        pts, given, local, errors = self._checked_goals(goals, snap)
        g_local = local.tolist()
        p2p, out = self.point_to_point, []
        # Python floats, not numpy scalars, in the loop (as Init.get_goals)
        for i, (s_xy, g_xy) in enumerate(zip(s_user.tolist(), pts.tolist(), strict=True)):
            start, goal = (s_xy[0], s_xy[1]), (g_xy[0], g_xy[1])
            moved = _moved(given[i], pts[i], snap) if snap else None
            if not s_free[i]:
                why = self.describe_point(start)
                if why is not None:
                    error = f"start {point_text(start)} is {why}"
                    out.append(GoalResult(goal, False, math.inf, None, error))
                    continue
            if i in errors:
                out.append(GoalResult(goal, False, math.inf, None, errors[i]))
                continue
            if moved is None:  # the compiled case of ``path``, to the same result
                r = p2p.answer(start, goal)
                if r is not None:
                    out.append(r)
                    continue
            a = p2p.query(s_local[i], g_local[i])
            if a.status != FOUND:
                out.append(GoalResult(goal, False, math.inf, None, None, moved))
                continue
            path = _user_path(self, goal, a.path)
            out.append(GoalResult(goal, True, a.length * self.unit, path, None, moved, a.path))
        return out

    def _local_pairs(self, starts, goals) -> tuple[np.ndarray, np.ndarray]:
        s = self.to_local(_points(starts))
        g = self.to_local(_points(goals))
        if len(s) != len(g):
            raise CdtError(f"{len(s)} starts but {len(g)} goals: pairs need one of each")
        return np.ascontiguousarray(s), np.ascontiguousarray(g)

    def paths(self, starts, goals) -> Paths:
        """Point-to-point for every pair (starts[i], goals[i]): (N, 2) arrays in, a ``Paths``
        of arrays out (lengths, status, and every path in one CSR array), each row
        ``path``'s answer bit for bit; the searches and the tracing run in one compiled loop."""
        s, g = self._local_pairs(starts, goals)
        status = np.empty(len(s), dtype=np.int8)
        length = np.empty(len(s))
        ptr, local = self.point_to_point.paths(s, g, status, length)
        found = status == FOUND
        xy = self.to_user(local)
        if xy is not local:  # each path ends at its goal as given (``_user_path``)
            xy[ptr[1:][found] - 1] = _points(goals)[found]
        return Paths(length * self.unit, status, found, ptr, xy)

    def lengths(self, starts, goals) -> tuple[np.ndarray, np.ndarray]:
        """``paths``' ``length`` and ``status`` alone, for distance tables where no path is
        wanted: the searches run in one compiled loop, with no Python between them."""
        s, g = self._local_pairs(starts, goals)
        status = np.empty(len(s), dtype=np.int8)
        length = np.empty(len(s))
        self.point_to_point.lengths(s, g, status, length)
        return length * self.unit, status

    def set_init(self, start, *, snap: bool = False, max_pieces: int = DEFAULT_MAX_PIECES) -> Init:
        """SetInit: exact encoding sets of every cutline for ``start``.

        ``start`` may be a list of points: one init from all of them (see ``set_init_sources``).
        ``max_pieces``: a CdtError stops an init whose envelopes grow past that many pieces
        (about ``cdt_cli.budget.BYTES_PER_PIECE`` bytes each), before its memory does.
        """
        if np.ndim(start) == 2:
            return self.set_init_sources(start, snap=snap, max_pieces=max_pieces)
        start = _point(start, "start")
        moved = None
        why = self.describe_point(start)
        if why is not None:
            if not snap or why == "not a finite point":
                raise CdtError(f"start {point_text(start)} is {why}")
            moved, start = start, self.snap(start)
        return self._init_local(tuple(self.to_local(start)), start, moved, max_pieces)

    def _init_local(self, local, start, moved, max_pieces: int) -> Init:
        """``set_init`` from a free local-frame point (``start`` as the user gave it, for a
        map planned in a projection; ``moved`` where snapping moved it)."""
        from cdt_cli.planning.setinit import CellGraph, set_init

        if self._graph is None:
            self._graph = CellGraph.build(self.topology)
        t0 = time.perf_counter()
        enc = set_init(self.topology, self._graph, self.locator, local, max_pieces=max_pieces)
        piece_ptr, piece_t, piece_root = enc.piece_ptr, enc.piece_t, enc.piece_root
        cand = build_candidates(
            self.topology, enc.start, enc.start_cells, enc.g, piece_ptr, piece_t, piece_root
        )
        elapsed = time.perf_counter() - t0
        stats = {**enc.stats, "seconds": elapsed}
        if self._projection is not None and start is not None:  # as given: projecting rounds
            stats["start"] = [float(start[0]), float(start[1])]
        if moved is not None:
            stats["snapped_from"] = list(moved)
        arrays = {
            "start": np.asarray(enc.start, dtype=np.float64),
            "start_cells": np.asarray(enc.start_cells, dtype=np.int32),
            "g": enc.g,
            "parent": enc.parent,
            "piece_ptr": piece_ptr,
            "piece_t": piece_t,
            "piece_root": piece_root,
            "cand_ptr": cand.ptr,
            "cand_table": cand.table,
            "cand_root": cand.root,
        }
        return Init(map=self, arrays=arrays, stats=stats)

    def set_init_sources(
        self, starts, *, snap: bool = False, max_pieces: int = DEFAULT_MAX_PIECES
    ) -> Init:
        """One SetInit from several starts (a Dijkstra seeded with all of them): every answer
        is the distance to the nearest start, and ``Init.source_of`` names that start
        (``max_pieces`` as in ``set_init``)."""
        from cdt_cli.planning.setinit import CellGraph, set_init_sources

        given = [_point(p, f"start {k}") for k, p in enumerate(np.asarray(starts, float))]
        if not given:
            raise CdtError("no start given")
        points, moved = [], {}
        for k, p in enumerate(given):
            why = self.describe_point(p)
            if why is not None and (not snap or why == "not a finite point"):
                raise CdtError(f"start {k} {point_text(p)} is {why}")
            points.append(p if why is None else self.snap(p))
            if why is not None:
                moved[k] = list(p)
        if self._graph is None:
            self._graph = CellGraph.build(self.topology)
        t0 = time.perf_counter()
        local = self.to_local(points)
        enc = set_init_sources(
            self.topology, self._graph, self.locator, local, max_pieces=max_pieces
        )
        cells = enc.cells_of_starts if len(points) > 1 else enc.start_cells
        cand = build_candidates(
            self.topology, enc.starts, cells, enc.g, enc.piece_ptr, enc.piece_t, enc.piece_root
        )
        stats = {**enc.stats, "seconds": time.perf_counter() - t0, "sources": len(points)}
        if moved:
            stats["snapped_from"] = {str(k): v for k, v in moved.items()}
        arrays = {
            "start": local[0],
            "sources": local,
            "start_cells": np.asarray(enc.start_cells, dtype=np.int32),
            "g": enc.g,
            "parent": enc.parent,
            "piece_ptr": enc.piece_ptr,
            "piece_t": enc.piece_t,
            "piece_root": enc.piece_root,
            "cand_ptr": cand.ptr,
            "cand_table": cand.table,
            "cand_root": cand.root,
        }
        return Init(map=self, arrays=arrays, stats=stats)

    def shortest_in_class(self, start, goal, encoding):
        """The shortest path from start to goal homotopic to a path with this CDT encoding
        (cells in order, as ``get-goal --encoding`` prints them): a ``homotopy.ClassPath``."""
        from cdt_cli.planning.homotopy import map_shortest_in_class

        return map_shortest_in_class(self, _point(start, "start"), _point(goal, "goal"), encoding)

    def pairs(
        self,
        starts,
        goals,
        *,
        jobs: int | None = None,
        scheduler: str | None = None,
        method: str = "auto",
        max_pieces: int = DEFAULT_MAX_PIECES,
    ):
        """Answer (starts[i], goals[i]) for every i, grouped by start: point-to-point searches
        for a start with few goals, one SetInit for one with many (``method`` "auto"; or
        "setinit", "p2p"), in parallel over ``jobs`` processes (default: every core) or a Dask
        ``scheduler``; ``max_pieces`` as in ``set_init`` (a start past it fails its rows)."""
        from cdt_cli.planning.pairs import pairs

        return pairs(
            self, starts, goals, jobs=jobs, scheduler=scheduler, method=method,
            max_pieces=max_pieces,
        )  # fmt: skip


@dataclass(eq=False)
class Init:
    """SetInit's result for one start: answers GetGoal for any goal."""

    map: Map
    arrays: dict[str, np.ndarray]
    stats: dict = field(default_factory=dict)
    _root_xy: tuple[np.ndarray, np.ndarray] | None = None
    _corners: set | None = None
    _cand: Candidates | None = None
    _planner: GoalEvaluator | None = None
    _tracer: GoalTracer | None = None

    def __getstate__(self) -> dict:
        """The map and the arrays; the compiled planner is rebuilt on first use after
        unpickling (it cannot be pickled itself)."""
        cached = ("_planner", "_root_xy", "_corners", "_cand", "_tracer")
        return {**self.__dict__, **dict.fromkeys(cached)}

    @property
    def start(self) -> tuple[float, float]:
        """The start, in the map's frame (as given, on a map planned in a projection)."""
        given = self.stats.get("start") if isinstance(self.stats, dict) else None
        if self.map._projection is not None and _is_point(given):
            return float(given[0]), float(given[1])
        s = self.map.to_user(self.arrays["start"])
        return float(s[0]), float(s[1])

    @property
    def candidates(self) -> Candidates:
        if self._cand is None:
            a = self.arrays
            self._cand = Candidates(ptr=a["cand_ptr"], table=a["cand_table"], root=a["cand_root"])
        return self._cand

    @property
    def planner(self) -> GoalEvaluator:
        """The compiled GetGoal over this init's candidates and the map's cells."""
        if self._planner is None:
            c = self.candidates
            xy, parent = self._roots()
            sides = root_sides(self.map.topology, c.root, xy, parent)
            self._planner = GoalEvaluator(
                self.map.locator.kernel_args(),
                c.ptr,
                c.kernel_rows,
                sides,
                np.ascontiguousarray(c.root, dtype=np.int32),
                xy,
                parent,
                np.ascontiguousarray(self.arrays["g"], dtype=np.float64),
            )
        return self._planner

    def _roots(self) -> tuple[np.ndarray, np.ndarray]:
        """Root coordinates and their parents: the chain answers are traced and summed along."""
        if self._root_xy is None:
            xy = np.vstack([self.map.topology.corners, self._local_starts()])
            parent = np.ascontiguousarray(self.arrays["parent"], dtype=np.int32)
            self._root_xy = (np.ascontiguousarray(xy), parent)
        return self._root_xy

    def _chain(self) -> tuple[np.ndarray, np.ndarray, set]:
        """Root coordinates, their parents and the set of corner coordinates, for tracing
        paths."""
        if self._corners is None:
            t = self.map.topology
            self._corners = set(map(tuple, t.corners[t.ring_corners].tolist()))  # not Steiner
        return (*self._roots(), self._corners)

    def _local_starts(self) -> np.ndarray:
        """(K, 2) every start in the topology's frame (root V + k is start k)."""
        return np.asarray(self.arrays.get("sources", self.arrays["start"])).reshape(-1, 2)

    @property
    def starts(self) -> np.ndarray:
        """(K, 2) every start of this init, in the map's frame (one row for a single start)."""
        return self.map.to_user(self._local_starts())

    def source_of(self, result: GoalResult) -> int | None:
        """Index of the start an answered goal's path comes from (None: not reachable)."""
        if result.path is None:
            return None
        d = np.hypot(*(self.starts - np.asarray(result.path[0], dtype=np.float64)).T)
        return int(np.argmin(d))

    def alternatives(self, goal, k: int) -> list:
        """Up to ``k`` pairwise non-homotopic shortest paths to ``goal``, shortest first (the
        first is ``get_goal``'s), each a ``homotopy.ClassPath`` with its ``encoding``."""
        from cdt_cli.planning.homotopy import map_alternatives

        if len(self.starts) > 1:
            raise CdtError("alternatives need an init from one start")
        return map_alternatives(self, _point(goal, "goal"), k)

    def shortest_in_class(self, goal, encoding):
        """``Map.shortest_in_class`` from this init's start; the class of ``get_goal``'s path
        (the encoding ``encoding()`` gives) is answered with that very path and length."""
        from cdt_cli.planning.homotopy import map_shortest_in_class

        if len(self.starts) > 1:
            raise CdtError("--in-class needs an init from one start")
        return map_shortest_in_class(
            self.map, self.start, _point(goal, "goal"), encoding, init=self
        )

    def distance_field(
        self,
        *,
        shape: tuple[int, int] | None = None,
        scale: float = 1.0,
        resolution: float | None = None,
        north_up: bool = False,
        dtype=np.float32,
    ) -> np.ndarray:
        """The exact distance at every pixel centre of the map's raster (rows x cols; inf where
        blocked or unreachable); ``scale`` times finer; a vector map's grid has cells of
        ``resolution`` map units (default 1), rows from the top with ``north_up``;
        ``field_grid`` says where pixels are."""
        from cdt_cli.planning.field import distance_field

        return distance_field(
            self, shape=shape, scale=scale, resolution=resolution, north_up=north_up, dtype=dtype
        )

    def field_grid(
        self,
        *,
        shape: tuple[int, int] | None = None,
        scale: float = 1.0,
        resolution: float | None = None,
        north_up: bool = False,
    ) -> dict:
        """Where ``distance_field``'s pixels lie in the map's frame: ``origin`` (the outer
        corner of pixel [0, 0]), ``step`` (signed map units per column and per row: the frame's
        scale times the grid step), ``shape``, the map's ``frame`` and ``crs`` when it has one;
        pixel [r, c] is the point origin + (c + 0.5, r + 0.5) * step."""
        from cdt_cli.planning.field import field_georef, map_grid

        grid = map_grid(
            self.map, shape=shape, scale=scale, resolution=resolution, north_up=north_up
        )
        return field_georef(self.map, grid)

    def save(self, path: str | os.PathLike) -> None:
        """Write the .cdtinit file atomically; it refers to the map file by path and id."""
        if self.map.file is None:
            raise CdtError("save the map first: an init file refers to its map file")
        map_abs = Path(self.map.file).resolve()
        try:
            rel = os.path.relpath(map_abs, Path(path).resolve().parent)
        except ValueError:
            rel = str(map_abs)
        meta = {
            "map_path": rel,
            "map_path_abs": str(map_abs),
            "map_id": self.map.map_id,
            "frame": self.map.frame.to_dict(),
            **({"crs": self.map.meta["crs"]} if self.map.meta.get("crs") else {}),
            "stats": self.stats,
        }
        cdtinit.save_init(
            path,
            self.arrays,
            map_id=self.map.map_id,
            params={"start": list(self.start)},
            meta=meta,
        )

    def distances(self, goals) -> np.ndarray:
        """Optimal length to each of (N, 2) goals; inf where unreachable or not free."""
        return self._answer(self.map.to_local(_points(goals)))[0] * self.map.unit

    def _answer(self, goals: np.ndarray):
        """(length, row, via) of every local-frame goal (local lengths), the minimum over every
        cell that holds it."""
        goals = np.ascontiguousarray(goals, dtype=np.float64).reshape(-1, 2)
        n = len(goals)
        length = np.empty(n)
        row = np.empty(n, dtype=np.int64)
        via = np.empty((n, 2))
        self.planner.answer(goals, length, row, via)
        return length, row, via

    #: ``get_goal(goal, *, snap=False) -> GoalResult``: GetGoal, the globally optimal path to
    #: one goal; compiled (``planning._getgoal.get_goal``), see its docstring.
    get_goal = _get_goal

    def _get_goal_checked(self, goal, *, snap: bool) -> GoalResult:
        """``get_goal`` with every check: the point parsed, errors and snapping."""
        goal = _point(goal, "goal")
        x, y = self.map.point_to_local(*goal)
        length, row, qx, qy = self.planner.answer_one(x, y)
        if row < 0:
            if not self.map.locator.locate_one(x, y):
                return self.get_goals([goal], snap=snap)[0]
            return GoalResult(goal, False, math.inf, None)
        local = self.local_path((x, y), (qx, qy), row)
        path = self._user_path(goal, local)
        return GoalResult(goal, True, length * self.map.unit, path, local_path=local)

    @property
    def tracer(self) -> GoalTracer:
        """The compiled tracing of this init's paths (and ``get_goal``'s common case)."""
        if self._tracer is None:
            xy, parent, corners = self._chain()
            root = np.ascontiguousarray(self.candidates.root, dtype=np.int32)
            frame = None if self.map._projection is not None else self.map.frame
            self._tracer = GoalTracer(
                self.planner, root, xy, parent, corners, frame, self.map.unit, GoalResult
            )
        return self._tracer

    def local_path(self, local_goal: tuple[float, float], via: tuple[float, float], row: int):
        """The local-frame waypoints of an answered goal (candidate ``row``, entry ``via``)."""
        root = int(self.candidates.root[row])
        return trace_path(local_goal, via, root, self.candidates.table[row], *self._chain())

    def _user_path(self, goal, local: np.ndarray) -> np.ndarray:
        return _user_path(self.map, goal, local)

    def encoding(self, result: GoalResult) -> list[int]:
        """The CDT encoding (cell sequence) of an answered goal's path; [] when unreachable."""
        from cdt_cli.planning.homotopy import cell_sequence

        if result.local_path is None:
            return []
        return cell_sequence(self.map.topology, self.map.locator, result.local_path)

    def get_goals(self, goals, *, snap: bool = False) -> list[GoalResult]:
        """GetGoal for many goals at once (vectorised), with paths."""
        pts, given, local, errors = self.map._checked_goals(goals, snap)
        local = np.ascontiguousarray(local, dtype=np.float64)
        length, row, via = self._answer(local)
        length *= self.map.unit
        ptr, local_xy = self.tracer.trace_many(local, row, via)
        user_xy = self.map.to_user(local_xy)
        out = []
        # Python numbers, not numpy scalars, in the loop: a tenth of the time a goal
        lengths, rows, ends = length.tolist(), row.tolist(), ptr.tolist()
        for i, (x, y) in enumerate(pts.tolist()):
            goal, moved = (x, y), _moved(given[i], pts[i], snap) if snap else None
            if i in errors:
                out.append(GoalResult(goal, False, math.inf, None, errors[i]))
            elif rows[i] < 0:
                out.append(GoalResult(goal, False, math.inf, None, None, moved))
            else:
                a, b = ends[i], ends[i + 1]
                local_path = local_xy[a:b].copy()
                path = local_path  # an identity frame shares the local path, as _user_path
                if user_xy is not local_xy:
                    path = user_xy[a:b].copy()
                    path[-1] = goal
                out.append(GoalResult(goal, True, lengths[i], path, None, moved, local_path))
        return out

    def get_goals_arrays(self, goals) -> tuple[np.ndarray, np.ndarray]:
        """(lengths, reachable) of (N, 2) goals as arrays, no paths: one compiled call."""
        length = self._answer(self.map.to_local(_points(goals)))[0] * self.map.unit
        return length, np.isfinite(length)

    def paths(self, goals) -> Paths:
        """GetGoal for (N, 2) goals answered as arrays, paths included: a ``Paths`` as
        ``Map.paths`` gives (status 0 found, 1 unreachable, 3 not in the free space), each
        length and path bit for bit ``get_goal``'s; the closed form and the tracing run
        compiled over the whole array, with no Python object per goal."""
        pts = _points(goals)
        local = np.ascontiguousarray(self.map.to_local(pts), dtype=np.float64)
        length, row, via = self._answer(local)
        ptr, local_xy = self.tracer.trace_many(local, row, via)
        xy = self.map.to_user(local_xy)
        found = row >= 0
        if xy is not local_xy:  # a path ends at its goal as given (see _user_path)
            xy[ptr[1:][found] - 1] = pts[found]
        located = self.map.locate_local(local) >= 0
        status = np.where(found, FOUND, np.where(located, UNREACHABLE, GOAL_NOT_FREE))
        return Paths(length * self.map.unit, status.astype(np.int8), found, ptr, xy)


def _moved(given: np.ndarray, pt: np.ndarray, snap: bool) -> tuple[float, float] | None:
    """The goal as given, when snapping moved it."""
    return tuple(given.tolist()) if snap and not np.array_equal(given, pt) else None


def _user_path(m: Map, goal, local: np.ndarray) -> np.ndarray:
    """A local path in the map's frame, ending at the goal as given (not at its round trip
    through the local frame)."""
    path = m.to_user(local)
    if path is not local:  # an identity frame shares the local path, which ends at the goal
        path[-1] = goal
    return path


def _is_point(p) -> bool:
    """Two finite floats (a point recorded in a file's stats)."""
    return (
        isinstance(p, list)
        and len(p) == 2
        and all(isinstance(v, float) and math.isfinite(v) for v in p)
    )


def _point(p, what: str) -> tuple[float, float]:
    try:
        x, y = p
        x, y = float(x), float(y)
    except (TypeError, ValueError):
        raise CdtError(f"{what} must be two numbers x y, got {p!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise CdtError(f"{what} ({x}, {y}) is not a finite point")
    return x, y


def _points(points) -> np.ndarray:
    a = np.asarray(points, dtype=np.float64)
    if a.ndim == 1 and a.shape == (2,):
        a = a[None]
    if a.ndim != 2 or a.shape[1] != 2:
        raise CdtError(f"points must be an (N, 2) array, got shape {a.shape}")
    return a


def build_map(
    source,
    *,
    occupied_thresh: float | None = None,
    free_thresh: float | None = None,
    negate: bool | None = None,
    unknown: str = "obstacle",
    frame: str | None = None,
    simplify: float | None = None,
    inflate: float = 0.0,
    method: str | None = None,
    close: int = 0,
    max_pixels: int = DEFAULT_MAX_PIXELS,
    max_vertices: int = DEFAULT_MAX_VERTICES,
    crs: str | None = None,
    progress=None,
) -> Map:
    """build-map: read a map file and build its convex-dissection topology graph.

    ``close``: closing radius in pixels that merges speckle (rasters only); ``max_pixels``:
    rasters with more pixels are refused before they are decoded; ``max_vertices``: maps whose
    free space has more vertices are refused once they are counted (``cdt_cli.budget``);
    ``crs``: a GeoJSON map's CRS ("EPSG:32629", "lonlat", "planar", ...; default the file's
    ``crs`` member, else plane coordinates), see ``cdt_cli.io.crs``.
    """
    from cdt_cli.build import build_topology, summary
    from cdt_cli.io.readers import read_source
    from cdt_cli.mesh.dissection import DEFAULT_METHOD

    t0 = time.perf_counter()
    if progress is not None:
        named = isinstance(source, (str, os.PathLike))
        progress(f"reading {Path(source).name}" if named else "reading the map")
    src = read_source(
        source,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
        negate=negate,
        unknown=unknown,
        frame=frame,
        close=close,
        max_pixels=max_pixels,
        crs=crs,
    )
    t_read = time.perf_counter() - t0
    method = method or DEFAULT_METHOD
    topo, local, times = build_topology(
        src,
        simplify=simplify,
        inflate=inflate,
        method=method,
        max_vertices=max_vertices,
        progress=progress,
    )
    t1 = time.perf_counter()
    if progress is not None:
        progress("point location")
    loc = Locator.build(topo)
    times = {"read": t_read, **times, "point_location": time.perf_counter() - t1}
    params = {
        **src.params,
        "simplify": (1.0 if src.occupied is not None else 0.0) if simplify is None else simplify,
        "inflate": inflate,
        "method": method,
    }
    meta = {
        "source": {"path": src.path, "kind": src.kind, "sha256": src.sha256},
        "params": params,
        "summary": summary(topo),
        "seconds": times,
        "raster_shape": list(src.occupied.shape) if src.occupied is not None else None,
    }
    if src.crs is not None:
        meta["crs"] = src.crs
    notes = list(src.notes)
    if src.pixel_metres is not None and inflate > 0:
        notes.append(
            f"--inflate {inflate:.12g} is in pixels (pixel frame): "
            f"{inflate * src.pixel_metres:.12g} m at the map's resolution {src.pixel_metres:g} m"
        )
    if notes:
        meta["notes"] = notes
    return Map(topology=topo, frame=local, meta=meta, _locator=loc)


def load_map(path: str | os.PathLike) -> Map:
    """Load a .cdtmap file (checked before use)."""
    topo, doc = _load_map_file(path)
    stored = load_locator_arrays(path, doc, topo)
    # The identity is the digest of the content, recomputed: an id written into the file
    # (re-signed, or copied from another map) is never trusted.
    meta = {**doc.meta, "map_id": _map_id(topo)}
    try:
        frame = Frame.from_dict(meta.get("frame", {}))
        check_map_meta(frame.origin + frame.scale, meta.get("raster_shape"))
        check_map_extent(frame.origin, frame.scale, topo.corners)
        if meta.get("crs") is not None:
            from cdt_cli.io.crs import map_crs

            map_crs(meta["crs"])
    except CdtError as e:
        raise CdtError(f"{path}: bad frame in map file: {e}") from None
    locator = Locator.from_arrays(stored, topo) if stored is not None else None
    return Map(topology=topo, frame=frame, meta=meta, file=str(path), _locator=locator)


def load_init(path: str | os.PathLike, *, map_path: str | os.PathLike | None = None) -> Init:
    """Load a .cdtinit file and the map it was made on (``map_path`` when it has moved)."""
    path = Path(path)
    head = cdtinit.load_init(path)
    if map_path is None:
        rel = path.resolve().parent / str(head.meta.get("map_path", ""))
        absolute = Path(str(head.meta.get("map_path_abs", "")))
        map_path = rel if rel.is_file() else absolute
        if not Path(map_path).is_file():
            raise CdtError(
                f"{path.name}: its map file {head.meta.get('map_path')} was not found "
                "(moved? pass --map)"
            )
    m = load_map(map_path)
    t = m.topology
    if head.header.get("source_sha256") != m.map_id:
        raise FileFormatError(f"{path.name} was made for another map than {Path(map_path).name}")
    cdtinit.check_against_map(head, path.name, len(t.corners), t.n_cells, t.n_cutlines)
    return Init(map=m, arrays=dict(head.arrays), stats=dict(head.meta.get("stats", {})))
