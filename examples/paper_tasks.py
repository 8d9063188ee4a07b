"""The paper's tasks: one start and four goals on each of its four environments.

    python examples/paper_tasks.py [OUT_DIR]      (default ./out)

Builds each bundled map (maps/tasks.json), runs SetInit at the task's start and GetGoal for its
goals, prints every optimal length with the time each stage took, and writes OUT_DIR/<map>.png:
the convex cells with the optimal paths drawn over them.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import cdt_cli
from cdt_cli.io.render import add_legend, topology_canvas, topology_legend, write_png

MAPS = Path(__file__).resolve().parent.parent / "maps"
PATH_COLOUR = (40, 40, 220)  # BGR red
START_COLOUR = (40, 160, 40)
GOAL_COLOUR = (200, 90, 20)


def picture(m: cdt_cli.Map, start, results: list[cdt_cli.GoalResult]):
    """The map's cells with every path, the start and the goals marked."""
    canvas = topology_canvas(m.topology, max_size=1000)
    thickness = max(2, round(canvas.size[0] / 300))
    for r in results:
        if r.path is not None:
            canvas.polyline(r.path, PATH_COLOUR, thickness=thickness)
    canvas.points([r.goal for r in results], GOAL_COLOUR, radius=2 * thickness)
    canvas.points([start], START_COLOUR, radius=3 * thickness)
    legend = [("start", START_COLOUR), ("goals", GOAL_COLOUR), ("optimal paths", PATH_COLOUR)]
    return add_legend(canvas.image, legend + topology_legend(m.topology)[2:4])


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    tasks = json.loads((MAPS / "tasks.json").read_text())
    print(f"{'map':<10} {'cells':>6} {'build':>8} {'SetInit':>8} {'GetGoal':>8}  lengths")
    for name, task in tasks.items():
        t0 = time.perf_counter()
        m = cdt_cli.build_map(MAPS / task["image"])
        t1 = time.perf_counter()
        init = m.set_init(task["start"])
        t2 = time.perf_counter()
        results = init.get_goals(task["goals"])
        t3 = time.perf_counter()
        lengths = "  ".join(f"{r.length:.2f}" for r in results)
        print(
            f"{name:<10} {m.topology.n_cells:>6} {t1 - t0:>7.2f}s {t2 - t1:>7.2f}s "
            f"{(t3 - t2) * 1e3:>6.2f}ms  {lengths}"
        )
        write_png(out / f"{name}.png", picture(m, task["start"], results))
    print(f"pictures in {out}/")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out"))
