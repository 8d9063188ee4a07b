"""get-goal --in-class / --alternatives: paths per homotopy class (planning.homotopy)."""

from __future__ import annotations

import math

from cdt_cli.errors import point_text


def write_classes(init, goals, in_class: str | None, alternatives: int | None, writer, outcome):
    """Write the class paths for each goal, noting each answer in ``outcome`` (exit code).

    ``--in-class ENC``: one row per goal, the shortest path homotopic to ENC; ``--alternatives
    K``: up to K rows per goal (shortest first), each with its ``rank`` and ``encoding``. A goal
    outside free space gets a row with its ``error``, one in another component an unreachable
    row; the other goals are still answered.
    """
    from cdt_cli.api import GoalResult
    from cdt_cli.errors import CdtError
    from cdt_cli.planning.homotopy import parse_encoding

    if len(init.starts) > 1:
        raise CdtError("--in-class and --alternatives need an init from one start")
    walk = parse_encoding(in_class) if in_class is not None else None
    for goal in goals:
        why = init.map.describe_point(goal)
        if why is not None:
            rows = [GoalResult(goal, False, math.inf, None, f"goal {point_text(goal)} is {why}")]
        elif walk is not None:
            rows = [init.shortest_in_class(goal, walk)]
        else:
            rows = init.alternatives(goal, alternatives) or [
                GoalResult(goal, False, math.inf, None)
            ]
        for rank, r in enumerate(rows):
            d = r.to_json()
            if walk is None and r.path is not None:
                d["rank"] = rank
            if isinstance(r, GoalResult):
                outcome.note(r)
            writer.write(d, r.turns)
