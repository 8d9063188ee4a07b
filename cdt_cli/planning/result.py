"""The answer for one goal, shared by every way of asking (GetGoal, pairs, homotopy classes)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# how a point-to-point query ended (``Search.query``; the codes of its enum): here, beside the
# answer, so that ``Map.path`` reads them without importing the search on every call
FOUND, UNREACHABLE, START_NOT_FREE, GOAL_NOT_FREE = range(4)


@dataclass(slots=True)
class GoalResult:
    """The answer for one goal (coordinates in the map's frame).

    Slots, and an ``__init__`` that only sets its fields: ``Init.get_goal``'s compiled case
    fills the slots directly (``planning._getgoal.slot_offsets``), which refuses anything else.
    """

    goal: tuple[float, float]
    reachable: bool
    length: float  # inf when unreachable or not answered
    path: np.ndarray | None  # (N, 2) waypoints start -> goal
    error: str | None = None  # why the goal could not be answered (outside, in an obstacle)
    snapped_from: tuple[float, float] | None = None  # the goal as given, when --snap moved it
    local_path: np.ndarray | None = field(default=None, repr=False)  # path in the local frame

    @property
    def turns(self) -> int:
        return 0 if self.path is None else max(len(self.path) - 2, 0)

    def to_json(self) -> dict:
        d = {
            "goal": list(self.goal),
            "reachable": self.reachable,
            "length": self.length if self.reachable else None,
            "path": self.path.tolist() if self.path is not None else None,
        }
        if self.error:
            d["error"] = self.error
        if self.snapped_from is not None:
            d["snapped_from"] = list(self.snapped_from)
        return d
