"""Point-to-point: the optimal path from one start to one goal, without a whole SetInit.

The convex cells are a navigation mesh and the cutlines its portals. The search
(``_point_to_point.pyx``) is SetInit made goal-directed: roots and their visibility windows are
events of one priority queue keyed by a lower bound on the path to the goal through them
(g + the Euclidean distance, or GetGoal's closed form over a window's interval), and it stops
once nothing still queued can beat the best candidate of the goal's cells. A map that answers
many queries adds a few landmarks' bounds (``landmarks.py``). The answer is
GetGoal's closed form over those candidates, so it equals ``Init.get_goal`` from a full SetInit
(docs/point_to_point.md has the method, the alternative measured and the figures).

A ``PointToPoint`` holds one reusable workspace per map: a query allocates nothing in the
kernel; only the path it returns is a new array.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import suppress
from dataclasses import dataclass

import numpy as np

from cdt_cli.errors import CdtError
from cdt_cli.mesh.locate import Locator
from cdt_cli.mesh.topology import Topology
from cdt_cli.planning._getgoal import UserResults
from cdt_cli.planning._point_to_point import LANDMARKS_AFTER, LANDMARKS_MAX, Search
from cdt_cli.planning.landmarks import (
    LANDMARK_MAX_CORNERS,
    LANDMARK_QUERIES,
    LANDMARKS,
    choose,
)
from cdt_cli.planning.result import FOUND, GoalResult
from cdt_cli.planning.setinit import MARGIN, MIN_WIDTH, CellGraph


@dataclass
class Answer:
    """One query's answer in the local frame: ``status`` (FOUND, UNREACHABLE, START_NOT_FREE or
    GOAL_NOT_FREE), the length (inf unless FOUND) and the waypoints (None unless FOUND)."""

    status: int
    length: float
    path: np.ndarray | None
    settled: int = 0  # roots settled (the search's work)
    windows: int = 0  # windows spread


class PointToPoint:
    """Point-to-point queries on one map's topology (local frame)."""

    def __init__(
        self,
        topo: Topology,
        graph: CellGraph,
        locator: Locator,
        results: UserResults,
        solve: Callable[[tuple[float, float]], tuple[np.ndarray, object]],
    ) -> None:
        """``results``: the map's frame for ``answer`` (``_getgoal.UserResults``); ``solve``:
        a SetInit from a local point, as (every corner's distance from it, its GetGoal), for
        the landmarks (``landmarks.choose``)."""
        self.search = Search(locator.kernel_args(), graph, topo, MARGIN, MIN_WIDTH)
        self._corners = set(map(tuple, topo.corners[topo.ring_corners].tolist()))
        self._results = results
        self._topo = topo
        self._solve = solve
        self.queries = 0  # asked of ``answer``, ``paths``, ``lengths`` and ``query`` so far

    def use_landmarks(self, k: int = LANDMARKS, after: int = LANDMARKS_AFTER) -> None:
        """Search with k landmarks (``landmarks.choose``) from a query's ``after``-th settled
        root; k = 0: with none. Checked before any SetInit is spent."""
        if not 0 <= k <= LANDMARKS_MAX or after < 1:
            raise ValueError(f"landmarks: 0 to {LANDMARKS_MAX}, read from a settled root (1 on)")
        evaluators, dists = choose(self._topo, self._solve, k)
        pinch = self._topo.pinch_corners().astype(np.uint8)
        self.search.set_landmarks(evaluators, dists, pinch, after)

    def expect(self, n: int) -> None:
        """Count n more queries; at LANDMARK_QUERIES in all, build the landmarks first (on a
        map of at most LANDMARK_MAX_CORNERS corners)."""
        self.queries += n
        if self.queries >= LANDMARK_QUERIES > self.queries - n:
            self._landmarks_due()

    def _landmarks_due(self) -> None:
        if self.search.landmarks or len(self._topo.corners) > LANDMARK_MAX_CORNERS:
            return
        # a landmark's SetInit over its pieces budget: the same answers without them
        with suppress(CdtError):
            self.use_landmarks()

    def answer(self, start, goal) -> GoalResult | None:
        """``Map.path``'s common case, compiled (``Search.path_result``): start and goal in
        the map's frame, two numbers each; None where the checks must answer."""
        self.queries += 1  # ``expect(1)``, written out: this call takes a few microseconds
        if self.queries == LANDMARK_QUERIES:
            self._landmarks_due()
        return self.search.path_result(self._results, self._corners, start, goal)

    def paths(self, starts: np.ndarray, goals: np.ndarray, status: np.ndarray, length: np.ndarray):
        """``Search.paths``: every pair of (N, 2) local-frame arrays searched and traced in one
        compiled loop, into ``status`` and ``length``; returns (ptr, xy), the CSR paths."""
        self.expect(len(starts))
        return self.search.paths(starts, goals, status, length, self._corners)

    def lengths(
        self, starts: np.ndarray, goals: np.ndarray, status: np.ndarray, length: np.ndarray
    ) -> None:
        """``Search.lengths``: ``paths`` without the paths, into ``status`` and ``length``."""
        self.expect(len(starts))
        self.search.lengths(starts, goals, status, length)

    def length(self, start: tuple[float, float], goal: tuple[float, float]) -> tuple[int, float]:
        """(status, length) alone: no path is traced."""
        return self.search.query(start[0], start[1], goal[0], goal[1])

    def query(self, start: tuple[float, float], goal: tuple[float, float]) -> Answer:
        """The optimal path from ``start`` to ``goal``, traced as GetGoal traces it."""
        self.expect(1)
        s = self.search
        status, length = s.query(start[0], start[1], goal[0], goal[1])
        if status != FOUND:
            return Answer(status, length, None, s.settled, s.windows)
        path = s.path(goal[0], goal[1], self._corners)
        return Answer(status, length, path, s.settled, s.windows)
