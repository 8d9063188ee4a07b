"""get-goal --in-class / --alternatives: paths per homotopy class (see cdt_cli.homotopy)."""

from __future__ import annotations

import sys


def write_classes(init, goals, in_class: str | None, alternatives: int | None, writer) -> int:
    """Write the class paths for each goal; returns how many goals had none (unreachable).

    ``--in-class ENC``: one row per goal, the shortest path homotopic to ENC; ``--alternatives
    K``: up to K rows per goal (shortest first), each with its ``rank`` and ``encoding``.
    """
    from cdt_cli.errors import CdtError
    from cdt_cli.homotopy import parse_encoding

    if len(init.starts) > 1:
        raise CdtError("--in-class and --alternatives need an init from one start")
    walk = parse_encoding(in_class) if in_class is not None else None
    missing = 0
    for goal in goals:
        if walk is not None:
            rows = [init.map.shortest_in_class(init.start, goal, walk)]
        else:
            rows = init.alternatives(goal, alternatives)
        if not rows:
            missing += 1
            print(
                f"cdt: goal ({goal[0]:g}, {goal[1]:g}) is unreachable from the start",
                file=sys.stderr,
            )
            writer.write({"goal": list(goal), "reachable": False, "length": None, "path": None}, 0)
        for rank, r in enumerate(rows):
            d = r.to_json()
            if walk is None:
                d["rank"] = rank
            writer.write(d, r.turns)
    return missing
