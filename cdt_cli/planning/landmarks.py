"""Landmarks for the point-to-point search: a second lower bound on the rest of a path.

A landmark is a point L whose distance d(L, v) to every corner v is known (one SetInit from
it) and whose distance to a query's goal x is one GetGoal. By the triangle inequality no path
from a corner v to x is shorter than |d(L, x) - d(L, v)| (ALT: Goldberg & Harrison, "Computing
the shortest path: A* search meets graph theory", SODA 2005). Where walls stand between v and
x, that bound is far above |v - x|, so the search (``_point_to_point.pyx``, ``lm_bound``)
leaves the roots that lead away from the goal unsettled: on bgmaps/AR0306SR a third fewer
events a query (docs/point_to_point.md).

The landmarks cost one SetInit each, once per map, and a GetGoal each per query; the map
builds them when it has answered LANDMARK_QUERIES point-to-point queries (or is asked for as
many in one call), where they have paid for themselves (docs/point_to_point.md), unless it
has more than LANDMARK_MAX_CORNERS corners.
"""

from collections.abc import Callable

import numpy as np

from cdt_cli.mesh.topology import Topology

#: landmarks a map builds: 8 settled 4 % fewer roots than 4 on bgmaps/AR0306SR, at twice the
#: SetInits and GetGoals
LANDMARKS = 4
#: point-to-point queries on a map after which it builds its landmarks (about where their
#: SetInits have paid for themselves: docs/point_to_point.md)
LANDMARK_QUERIES = 1000
#: the most corners of a map that builds its landmarks by itself: each landmark's SetInit and
#: GetGoal hold some 320 bytes a corner (sc1/IceFloes, bgmaps/AR0306SR), so four hold 64 MB
#: here, and a larger map gets them only when asked (``Map.use_landmarks``)
LANDMARK_MAX_CORNERS = 50_000


def choose(
    topo: Topology, solve: Callable[[tuple[float, float]], tuple[np.ndarray, object]], k: int
) -> tuple[list, np.ndarray]:
    """Up to k landmarks at reflex corners (no pinch) of the component with most of them,
    each as far (by path) from those chosen before as any (farthest-point order, the classic
    choice: a landmark behind the goal, seen from the start, gives the tightest bound): ``solve``
    (local point -> (every corner's distance from it, its GetGoal)). Returns the GetGoals
    and the (V, k) distances, row by corner."""
    # no landmark at a pinch (``Topology.pinch_corners``): the triangle inequality fails
    # through one, as a path into it from one wedge does not go on into the other
    comp = topo.corner_component()
    reflex = np.flatnonzero(topo.corner_reflex & (comp >= 0) & ~topo.pinch_corners())
    if k <= 0 or len(reflex) == 0:
        return [], np.zeros((len(topo.corners), 0))
    biggest = np.bincount(comp[reflex]).argmax()
    cand = reflex[comp[reflex] == biggest]
    xy = topo.corners[cand]
    # the first: the corner farthest from the others' centre (no SetInit spent on finding it)
    first = cand[np.argmax(np.hypot(*(xy - xy.mean(axis=0)).T))]
    evaluators, dists = [], []
    nearest = np.full(len(cand), np.inf)
    pick = first
    for _ in range(k):
        g, evaluator = solve((float(topo.corners[pick, 0]), float(topo.corners[pick, 1])))
        evaluators.append(evaluator)
        dists.append(np.asarray(g[: len(topo.corners)], dtype=np.float64))
        nearest = np.minimum(nearest, dists[-1][cand])
        far = np.where(np.isfinite(nearest), nearest, -1.0)
        if far.max() <= 0:
            break
        pick = cand[np.argmax(far)]
    return evaluators, np.ascontiguousarray(np.stack(dists, axis=1))
