"""Build a bundled map, plan from one start, and answer one goal and a batch of goals."""

from pathlib import Path

import numpy as np

import cdt_cli

here = Path(__file__).resolve().parent
m = cdt_cli.build_map(here.parent / "maps" / "cluttered.png")
m.save("cluttered.cdtmap")
init = cdt_cli.load_map("cluttered.cdtmap").set_init((60, 60))
init.save("cluttered.cdtinit")

r = init.get_goal((940, 940))
print(f"length {r.length:.3f} with {r.turns} turns")
print(np.round(r.path, 2))

goals = np.random.default_rng(0).uniform(0, 1000, (100_000, 2))
d = init.distances(goals)
ok = np.isfinite(d)
print(f"{ok.sum()} of {len(goals)} random points reachable, farthest {d[ok].max():.1f}")
