"""A ROS map in world coordinates (metres) with the robot's radius.

    python examples/ros_robot_radius.py [OUT_DIR]      (default ./out)

Plans for a TurtleBot3 Burger (radius 0.105 m) on the turtlebot3_world map: obstacles are grown
by the radius, so the path is for the robot's centre and keeps it clear of every wall. Start and
goal are in the map's world frame, as RViz shows them. Prints the path in metres and writes
OUT_DIR/turtlebot3_path.json (the path) and OUT_DIR/turtlebot3.png (a picture).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cdt_cli
from cdt_cli.io.render import (
    MapCanvas,
    add_legend,
    draw_cells,
    draw_cutlines,
    draw_free_space,
    draw_walls,
    write_png,
)

MAP = Path(__file__).resolve().parent.parent / "maps/real/turtlebot3_world/turtlebot3_world.yaml"
ROBOT_RADIUS = 0.105  # metres: TurtleBot3 Burger
START = (-2.0, -0.5)  # the simulator's spawn point
GOAL = (1.8, 0.5)


def zoomed_canvas(m: cdt_cli.Map, margin: float = 0.3, size: int = 700) -> MapCanvas:
    """A canvas on the free space only (most of this map is unknown), cells and walls drawn."""
    pad = margin / m.unit  # the topology (and the canvas) are in the map's pixel frame
    lo, hi = m.topology.corners.min(axis=0) - pad, m.topology.corners.max(axis=0) + pad
    canvas = MapCanvas.fit([*lo, *hi], min_size=size, max_size=size)
    draw_free_space(canvas, m.topology)
    draw_cells(canvas, m.topology)
    draw_walls(canvas, m.topology)
    draw_cutlines(canvas, m.topology)
    return canvas


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    bare = cdt_cli.build_map(MAP)
    robot = cdt_cli.build_map(MAP, inflate=ROBOT_RADIUS)
    point = bare.set_init(START).get_goal(GOAL)
    r = robot.set_init(START).get_goal(GOAL)
    if not r.reachable:
        sys.exit(f"goal {GOAL} is unreachable for a robot of radius {ROBOT_RADIUS} m")
    print(f"map frame: {robot.frame.name} (metres), robot radius {ROBOT_RADIUS} m")
    print(f"start {START} -> goal {GOAL}")
    print(f"length {r.length:.3f} m with {r.turns} turns (a point robot: {point.length:.3f} m)")
    for x, y in r.path:
        print(f"  ({x:7.3f}, {y:7.3f})")
    (out / "turtlebot3_path.json").write_text(
        json.dumps({"radius": ROBOT_RADIUS, **r.to_json()}, indent=1) + "\n"
    )
    canvas = zoomed_canvas(robot)
    canvas.polyline(point.local_path, (160, 160, 160), thickness=2)
    canvas.polyline(r.local_path, (40, 40, 220), thickness=3)
    canvas.points(robot.to_local([START]), (40, 160, 40), radius=6)
    canvas.points(robot.to_local([GOAL]), (200, 90, 20), radius=6)
    legend = [("robot path (inflated map)", (40, 40, 220)), ("point path", (160, 160, 160))]
    write_png(out / "turtlebot3.png", add_legend(canvas.image, legend))
    print(f"path and picture in {out}/")


if __name__ == "__main__":
    main(Path(sys.argv[1] if len(sys.argv) > 1 else "out"))
