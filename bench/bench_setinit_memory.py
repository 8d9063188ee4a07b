"""SetInit's time and peak RSS on the inputs where its envelope pool used to blow up.

Run from the repo root: ``python bench/bench_setinit_memory.py`` builds each input once, then
runs ``cdt set-init`` ``--repeat`` times as fresh processes (bench_scale.run: wall seconds, the
``set_init`` stage from ``--json``, peak RSS from ru_maxrss) and prints the medians with the
number of envelope pieces kept (docs/profile.md, "SetInit memory").
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_scale import MEM_LIMIT, ROOT, inputs, run  # noqa: E402

#: The bundled map and its start (maps/tasks.json).
BUNDLED = {"cluttered": (ROOT / "maps" / "cluttered.png", (500.0, 500.0))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inputs", nargs="*", default=["star-4k", "squares-10k", "cluttered"])
    ap.add_argument("--repeat", type=int, default=3, help="set-init runs per input")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per command")
    ap.add_argument("--mem-limit", type=float, default=8.0, help="GiB of address space a command")
    a = ap.parse_args()
    MEM_LIMIT[0] = int(a.mem_limit * (1 << 30))
    print("| input | pieces | set-init s | of which set_init s | set-init peak RSS MiB |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        made = inputs(folder, [n for n in a.inputs if n not in BUNDLED])
        made.update({n: BUNDLED[n] for n in a.inputs if n in BUNDLED})
        for name in a.inputs:
            source, start = made[name]
            cdtmap = folder / f"{name}.cdtmap"
            build = run(["build-map", str(source), "-o", str(cdtmap), "-q", "--json"], a.timeout)
            if build["code"] != 0:
                print(f"| {name} | build exit {build['code']} | - | - | - |", flush=True)
                continue
            cmd = ["set-init", str(cdtmap), "--start", f"{start[0]:g}", f"{start[1]:g}"]
            cmd += ["--snap", "-q", "--json", "-o", str(folder / f"{name}.cdtinit")]
            runs = [run(cmd, a.timeout) for _ in range(a.repeat)]
            ok = [r for r in runs if r["code"] == 0]
            if not ok:
                r = runs[0]
                print(
                    f"| {name} | - | exit {r['code']} after {r['seconds']:.1f} | - "
                    f"| {r['rss_mib']:.0f} |",
                    flush=True,
                )
                continue
            stats = ok[0]["json"]
            print(
                f"| {name} | {stats.get('pieces', '-')} "
                f"| {statistics.median(r['seconds'] for r in ok):.2f} "
                f"| {statistics.median(r['json']['seconds']['set_init'] for r in ok):.2f} "
                f"| {statistics.median(r['rss_mib'] for r in ok):.0f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
