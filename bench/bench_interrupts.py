"""What servicing Ctrl-C costs the compiled loops, and how soon an interrupt lands.

Times the batch GetGoal (``Init.distances``) and the distance field on a speckle map (3000 x
3000 pixels, 30000 random boxes), then interrupts ``cdt get-goal`` (2 million goals) and
``cdt distance-field --scale 4`` three seconds in and reports how long each took to exit.
Run it on the tree before and after a change to compare the medians (the machine is shared:
quote ratios of medians, not single runs).

    python bench/bench_interrupts.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from cdt_cli import api


def speckle(folder: Path) -> Path:
    rng = np.random.default_rng(0)
    img = np.full((3000, 3000), 255, np.uint8)
    for _ in range(30000):
        x, y = rng.integers(0, 2990, 2)
        img[y : y + rng.integers(2, 8), x : x + rng.integers(2, 8)] = 0
    cv2.imwrite(str(folder / "speckle.png"), img)
    m = api.build_map(folder / "speckle.png")
    m.save(folder / "speckle.cdtmap")
    m.set_init((3, 3)).save(folder / "speckle.cdtinit")
    return folder / "speckle.cdtinit"


def median_seconds(work, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        work()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def interrupted_after(args: list[str]) -> float:
    """Seconds from SIGINT to the exit of ``cdt args``, interrupted a second after it starts
    its work (after a two-second start)."""
    p = subprocess.Popen(
        [sys.executable, "-m", "cdt_cli", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    time.sleep(3.0)
    t = time.monotonic()
    p.send_signal(signal.SIGINT)
    p.wait(timeout=120)
    return time.monotonic() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        init_file = speckle(Path(tmp))
        init = api.load_init(init_file)
        goals = np.random.default_rng(0).uniform(0, 3000, (2_000_000, 2))
        init.distances(goals[:1000])
        field = median_seconds(lambda: init.distance_field(scale=1.0), args.repeats)
        batch = median_seconds(lambda: init.distances(goals), args.repeats)
        print(f"distance field 3000 x 3000   median {field:.3f} s")
        print(f"GetGoal batch of 2,000,000   median {batch:.3f} s")
        np.savetxt(Path(tmp) / "goals.txt", goals, fmt="%.3f")
        for what, args in (
            ("get-goal", ["get-goal", str(init_file), "--goals", f"{tmp}/goals.txt", "-q"]),
            (
                "distance-field",
                ["distance-field", str(init_file), "-o", f"{tmp}/f.npy", "--scale", "4"],
            ),
        ):
            print(f"SIGINT to exit ({what}) {interrupted_after(args):.3f} s")


if __name__ == "__main__":
    main()
