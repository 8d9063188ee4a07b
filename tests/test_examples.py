"""Every example runs as a user would run it (subprocess, own output folder) and its outputs hold:
paths start and end where asked, lengths are consistent, the CI check passes and fails."""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from cli_run import CDT

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
ENV = {
    **os.environ,
    "CDT": " ".join(CDT),
    "PYTHON": sys.executable,
}


def _run(*cmd: str | Path, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(c) for c in cmd], capture_output=True, text=True, env=env or ENV, timeout=300
    )


def _polyline_length(path) -> float:
    p = np.asarray(path, np.float64)
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def test_paper_tasks(tmp_path):
    r = _run(sys.executable, EXAMPLES / "paper_tasks.py", tmp_path)
    assert r.returncode == 0, r.stderr
    tasks = json.loads((REPO / "maps" / "tasks.json").read_text())
    rows = {line.split()[0]: line.split() for line in r.stdout.splitlines()}
    for name, task in tasks.items():
        lengths = [float(v) for v in rows[name][-len(task["goals"]) :]]
        straight = [math.dist(task["start"], g) for g in task["goals"]]
        assert all(s <= v < 10 * s for s, v in zip(straight, lengths, strict=True)), name
        image = cv2.imread(str(tmp_path / f"{name}.png"))
        assert image is not None and image.shape[0] > 100 and image.shape[1] > 100


def _clearance_px(occupied: np.ndarray, pts_px: np.ndarray, reach: int = 6) -> float:
    """Smallest distance from the points to any blocked pixel square (pixel units)."""
    best = math.inf
    for x, y in pts_px:
        c0, r0 = int(x) - reach, int(y) - reach
        win = occupied[max(r0, 0) : r0 + 2 * reach + 1, max(c0, 0) : c0 + 2 * reach + 1]
        rows, cols = np.nonzero(win)
        dx = np.maximum(np.abs(cols + max(c0, 0) + 0.5 - x) - 0.5, 0)
        dy = np.maximum(np.abs(rows + max(r0, 0) + 0.5 - y) - 0.5, 0)
        if len(dx):
            best = min(best, float(np.hypot(dx, dy).min()))
    return best


def test_ros_robot_radius_keeps_the_robot_clear(tmp_path):
    r = _run(sys.executable, EXAMPLES / "ros_robot_radius.py", tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "turtlebot3_path.json").read_text())
    path = np.array(doc["path"])
    assert doc["reachable"] and doc["radius"] == pytest.approx(0.105)
    assert doc["length"] == pytest.approx(_polyline_length(path), rel=1e-9)
    printed = [
        tuple(map(float, line.strip(" ()").split(",")))
        for line in r.stdout.splitlines()
        if line.startswith("  (")
    ]
    assert np.allclose(printed, path, atol=1e-3)
    # Clearance on the raster: every point of the path is at least the radius from a blocked or
    # unknown pixel (the map's thresholds, world -> pixel frame as map_server).
    folder = REPO / "maps/real/turtlebot3_world"
    cfg = yaml.safe_load((folder / "turtlebot3_world.yaml").read_text())
    img = cv2.imread(str(folder / cfg["image"]), cv2.IMREAD_GRAYSCALE)
    occupied = (1.0 - img / 255.0) >= cfg["free_thresh"]
    res, (ox, oy, _) = cfg["resolution"], cfg["origin"]
    t = np.linspace(0, 1, 50)[:, None]
    samples = np.concatenate([a + t * (b - a) for a, b in zip(path[:-1], path[1:], strict=True)])
    px = np.column_stack([(samples[:, 0] - ox) / res, img.shape[0] - (samples[:, 1] - oy) / res])
    assert _clearance_px(occupied, px) * res >= 0.105 - 1e-6
    assert cv2.imread(str(tmp_path / "turtlebot3.png")) is not None


def _stations(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_ci_check_stations_passes_then_fails_on_a_tighter_budget(tmp_path):
    script = EXAMPLES / "ci_check_stations.sh"
    ok = _run("bash", script, tmp_path / "ok")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    stations = _stations(EXAMPLES / "stations.csv")
    answers = [json.loads(line) for line in (tmp_path / "ok" / "answers.jsonl").open()]
    assert len(answers) == len(stations)
    assert all(
        a["reachable"] and a["length"] <= float(s["max_length"])
        for s, a in zip(stations, answers, strict=True)
    )
    assert f"all {len(stations)} stations" in ok.stdout

    tight = stations[0] | {"max_length": f"{answers[0]['length'] * 0.9:.3f}"}
    outside = {"name": "pier", "x": "-5", "y": "1", "max_length": "100"}
    csv_path = tmp_path / "tight.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(stations[0]))
        w.writeheader()
        w.writerows([tight, *stations[1:], outside])
    bad = _run("bash", script, tmp_path / "bad", csv_path)
    assert bad.returncode == 1
    report = {line.split()[0]: line for line in bad.stdout.splitlines()[1:]}
    assert "over budget" in report[tight["name"]]
    assert "outside the map" in report["pier"]
    assert all(report[s["name"]].endswith("ok") for s in stations[1:])
    assert "2 of" in bad.stderr


def test_replan_loop_gets_home(tmp_path):
    r = _run(sys.executable, EXAMPLES / "replan_loop.py", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "home after" in r.stdout
    with open(tmp_path / "replan_trajectory.csv", newline="") as f:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    remaining = [row["remaining"] for row in rows]
    assert remaining[-1] == 0.0 and (rows[-1]["x"], rows[-1]["y"]) == (500.0, 500.0)
    # each step drives 40 px along the current optimal path, with a few pixels of drift
    assert all(10 < a - b < 70 for a, b in zip(remaining[:-2], remaining[1:-1], strict=True))
    assert cv2.imread(str(tmp_path / "replan.png")) is not None
