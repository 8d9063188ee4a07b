"""OMPL's asymptotically optimal planners on cdt's conservative free space.

States live in a 2D RealVectorStateSpace over the map's bounds. A state is valid when its
sub-cell of ``free`` (see ``peers.free_raster``, eroded, k sub-cells per map unit) is free; a
motion is valid when every sample along the segment, spaced ``STEP`` sub-cells apart, is. The
objective is path length. One run records when the best cost first becomes finite (t_init) and
first drops to ``target`` (t_1%) by polling the planner from its termination condition; PRM*
has no cost accessor in the bindings, so it gets a cost threshold (solve returns when met) and
a separate run for its first solution.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

PLANNERS = ("RRT*", "PRM*", "Informed-RRT*", "BIT*")
STEP = 0.5  # motion sampling step, in sub-cells of the validity grid


@njit(cache=True)
def segment_free(free: np.ndarray, k: float, x0: float, y0: float, x1: float, y1: float) -> bool:
    """Every sample of the segment, STEP sub-cells apart (ends included), is a free sub-cell."""
    h, w = free.shape
    n = int(math.ceil(math.hypot(x1 - x0, y1 - y0) * k / STEP)) + 1
    for i in range(n + 1):
        t = i / n
        c = int(math.floor((x0 + (x1 - x0) * t) * k))
        r = int(math.floor((y0 + (y1 - y0) * t) * k))
        if c < 0 or r < 0 or c >= w or r >= h or not free[r, c]:
            return False
    return True


def _problem(free: np.ndarray, k: int, start, goal):
    from ompl import base as ob

    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, 0.0)
    bounds.setLow(1, 0.0)
    bounds.setHigh(0, free.shape[1] / k)
    bounds.setHigh(1, free.shape[0] / k)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    h, w = free.shape

    def valid(s) -> bool:
        c, r = int(s[0] * k), int(s[1] * k)
        return 0 <= c < w and 0 <= r < h and bool(free[r, c])

    class Motion(ob.MotionValidator):
        def checkMotion(self, s1, s2, *_):
            return segment_free(free, float(k), s1[0], s1[1], s2[0], s2[1])

    si.setStateValidityChecker(valid)
    motion = Motion(si)
    si.setMotionValidator(motion)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    a, b = space.allocState(), space.allocState()
    a[0], a[1] = start
    b[0], b[1] = goal
    pdef.setStartAndGoalStates(a, b)
    obj = ob.PathLengthOptimizationObjective(si)
    pdef.setOptimizationObjective(obj)
    # keep the Python-side objects alive as long as the problem
    return si, pdef, obj, (space, bounds, motion, valid, a, b)


def _planner(name: str, si):
    from ompl import geometric as og

    return {
        "RRT*": og.RRTstar,
        "PRM*": og.PRMstar,
        "Informed-RRT*": og.InformedRRTstar,
        "BIT*": og.BITstar,
    }[name](si)


def _solve(free, k, start, goal, name, target, cap, threshold):
    """One planner run; returns (t_init, t_target, final cost), None where not reached."""
    from ompl import base as ob

    si, pdef, obj, keep = _problem(free, k, start, goal)
    obj.setCostThreshold(ob.Cost(threshold))
    planner = _planner(name, si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    polled = hasattr(planner, "bestCost")
    t_init = t_target = None
    t0 = time.perf_counter()

    def stop() -> bool:
        nonlocal t_init, t_target
        now = time.perf_counter() - t0
        if polled:
            c = planner.bestCost().value()
            if t_init is None and math.isfinite(c):
                t_init = now
            if t_target is None and c <= target:
                t_target = now
                return True
        return now > cap

    # PRM* evaluates its condition in a helper thread that the GIL would deadlock: C++ timer
    planner.solve(
        ob.PlannerTerminationCondition(stop) if polled else ob.timedPlannerTerminationCondition(cap)
    )
    elapsed = time.perf_counter() - t0
    cost = pdef.getSolutionPath().cost(obj).value() if pdef.hasExactSolution() else math.inf
    if not polled and math.isfinite(cost):
        t_init = elapsed if threshold == math.inf else None
        t_target = elapsed if cost <= target else None
    del keep
    return t_init, t_target, cost


def run(
    free: np.ndarray, k: int, start, goal, name: str, optimum: float, seed: int, cap: float
) -> dict:
    """Plan start -> goal with OMPL planner ``name``; times to first and to 1% solutions.

    Call in a fresh process per seed: OMPL's seed can be set only once per process.
    """
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed)
    target = 1.01 * optimum
    if name == "PRM*":
        t_init, _, _ = _solve(free, k, start, goal, name, target, cap, math.inf)
        _, t_target, cost = _solve(free, k, start, goal, name, target, cap, target)
    else:
        t_init, t_target, cost = _solve(free, k, start, goal, name, target, cap, 0.0)
    return {
        "planner": name,
        "seed": seed,
        "t_init": t_init,
        "t_1pct": t_target,
        "cost": cost,
        "ratio": cost / optimum,
    }
