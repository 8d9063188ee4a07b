"""A robot going home that re-plans from wherever it actually is, at every control step.

    python examples/replan_loop.py [OUT_DIR]      (default ./out)

The paper's two-thread use: SetInit runs once, in a worker thread, for the base; the control
loop then calls only GetGoal, for the robot's current position (paths are symmetric: the optimal
path base -> robot, reversed, takes the robot home). Each step the robot drives a fixed distance
along that path, with some drift, as a real robot would, and the next GetGoal corrects for it.
Prints the remaining distance per step and writes OUT_DIR/replan_trajectory.csv and
OUT_DIR/replan.png.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import cdt_cli
from cdt_cli.io.render import add_legend, topology_canvas, write_png

MAP = Path(__file__).resolve().parent.parent / "maps" / "cluttered.png"
BASE = (500.0, 500.0)
ROBOT = (960.0, 960.0)
STEP = 40.0  # pixels driven per control step
DRIFT = 4.0  # standard deviation of the position error per step


def advance(path: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` along a polyline from its first point (its end if shorter)."""
    seg = np.diff(path, axis=0)
    lengths = np.hypot(seg[:, 0], seg[:, 1])
    ends = np.cumsum(lengths)
    k = int(np.searchsorted(ends, distance))
    if k >= len(seg):
        return path[-1].copy()
    into = distance - (ends[k] - lengths[k])
    return path[k] + seg[k] * (into / lengths[k])


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    m = cdt_cli.build_map(MAP)
    with ThreadPoolExecutor(1) as planner:
        pending = planner.submit(m.set_init, BASE)  # the SetInit thread
        init = pending.result()  # a real robot would keep its old plan until this is ready
    rng = np.random.default_rng(7)
    pos = np.array(ROBOT)
    trajectory = []
    print(f"base {BASE}, robot at {ROBOT}: one SetInit, then one GetGoal per step")
    print(f"{'step':>4} {'x':>8} {'y':>8} {'remaining':>10} {'GetGoal':>9}")
    for step in range(1, 1000):
        t0 = time.perf_counter()
        r = init.get_goal(tuple(pos), snap=True)
        dt = time.perf_counter() - t0
        if not r.reachable:
            sys.exit(f"the robot at ({pos[0]:.1f}, {pos[1]:.1f}) cannot reach the base")
        print(f"{step:>4} {pos[0]:>8.1f} {pos[1]:>8.1f} {r.length:>10.1f} {dt * 1e3:>7.2f}ms")
        trajectory.append((step, *pos, r.length))
        if r.length <= STEP:
            trajectory.append((step + 1, *BASE, 0.0))
            break
        home = r.path[::-1]  # robot -> base
        target = advance(home, STEP)
        drifted = target + rng.normal(0.0, DRIFT, 2)
        pos = drifted if m.describe_point(tuple(drifted)) is None else target
    else:
        sys.exit(f"not home after {step} steps")
    print(f"home after {step} steps")
    rows = "".join(f"{s},{x:.3f},{y:.3f},{d:.3f}\n" for s, x, y, d in trajectory)
    (out / "replan_trajectory.csv").write_text("step,x,y,remaining\n" + rows)
    canvas = topology_canvas(m.topology, max_size=800)
    canvas.polyline(init.get_goal(ROBOT).path, (160, 160, 160), thickness=2)
    canvas.polyline(np.array([(x, y) for _, x, y, _ in trajectory]), (40, 40, 220), thickness=2)
    canvas.points([BASE], (40, 160, 40), radius=6)
    legend = [("driven (with drift)", (40, 40, 220)), ("first plan", (160, 160, 160))]
    write_png(out / "replan.png", add_legend(canvas.image, legend))


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out"))
