"""Scale: build-map and set-init on speckled rasters and large GeoJSON maps, time and peak RSS.

Run from the repo root: ``python bench/bench_scale.py`` prints issue #12's figures (speckle 30 %
at 1000^2 and 2000^2: build time, peak RSS, set-init on the 1000^2; a 50k-vertex star
obstacle: .cdtmap size and build time) next to the issue's targets. ``--set-init`` prints
issue #24's: set-init on fan-shaped dissections (10k- and 50k-gon circles, a 10k star; circles
and stars of 20k and 40k vertices for the peak's growth per doubling) and a 2000^2 speckle map
alongside, with the pieces kept and the peak RSS. ``--profile`` instead
prints the per-stage table of docs/profile.md ("End to end"): speckle 1000^2, stars of 10k,
20k and 50k vertices and 10k small square obstacles. Every command runs as a fresh
``python -m cdt_cli`` process (peak RSS is that process's ru_maxrss), ``--timeout`` seconds at
most; the build's own stage times come from ``--json``, the sub-stages from its progress
lines on stderr, time-stamped as they arrive.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # a plain folder: site-packages may hold a "tests"

from scale_maps import (  # noqa: E402
    circle_geojson,
    save_png,
    speckle,
    squares_geojson,
    star_geojson,
    write_json,
)

#: Address-space cap of every command (bytes): a run that would take the machine's memory
#: fails instead (set by --mem-limit).
MEM_LIMIT = [8 << 30]


def _cap_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEM_LIMIT[0], MEM_LIMIT[0]))


def run(args: list[str], timeout: float) -> dict:
    """One cdt command in a fresh process: its seconds, peak RSS (MiB), JSON output and the
    progress lines of stderr with the second each arrived at (None on a timeout)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    p = subprocess.Popen(
        [sys.executable, "-m", "cdt_cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=_cap_memory,
    )
    lines: list[tuple[float, str]] = []

    def read_stderr() -> None:
        for line in p.stderr:
            lines.append((time.perf_counter() - t0, line.rstrip("\n")))

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    timer = threading.Timer(timeout, p.kill)
    timer.start()
    out = p.stdout.read()
    _, status, usage = os.wait4(p.pid, 0)
    timer.cancel()
    reader.join(5)
    seconds = time.perf_counter() - t0
    code = os.waitstatus_to_exitcode(status)
    result = {
        "code": code,
        "seconds": seconds,
        "rss_mib": usage.ru_maxrss / 1024,
        "stderr": lines,
        "json": None,
    }
    if code == 0:
        result["json"] = json.loads(out)
    return result


def build_and_init(
    source: Path, start: tuple[float, float], timeout: float, *, init: bool = True
) -> dict:
    """build-map then (if ``init``) set-init (``--snap``) on one input; their run() results
    and the map file's size."""
    with tempfile.TemporaryDirectory() as tmp:
        cdtmap = Path(tmp) / "m.cdtmap"
        build = run(["build-map", str(source), "-o", str(cdtmap), "--json"], timeout)
        size = cdtmap.stat().st_size if cdtmap.exists() else None
        result = {"build": build, "init": None, "cdtmap_bytes": size}
        if init and build["code"] == 0:
            cmd = ["set-init", str(cdtmap), "--start", f"{start[0]:g}", f"{start[1]:g}"]
            out = str(Path(tmp) / "i.cdtinit")
            result["init"] = run([*cmd, "--snap", "-o", out, "--json"], timeout)
    return result


def inputs(folder: Path, which: list[str]) -> dict[str, tuple[Path, tuple[float, float]]]:
    """The named inputs written into ``folder``, each with a start point."""
    made = {}
    for name in which:
        kind, _, size = name.partition("-")
        if kind == "speckle":
            n = int(size)
            made[name] = (save_png(speckle(n), folder / f"{name}.png"), (n / 2, n / 2))
        elif kind == "star":
            doc = star_geojson(int(size.rstrip("k")) * 1000)
            made[name] = (write_json(doc, folder / f"{name}.geojson"), (1.0, 1.0))
        elif kind == "circle":
            doc = circle_geojson(int(size.rstrip("k")) * 1000)
            made[name] = (write_json(doc, folder / f"{name}.geojson"), (1.0, 1.0))
        elif kind == "squares":
            doc = squares_geojson(int(size.rstrip("k")) * 1000)
            made[name] = (write_json(doc, folder / f"{name}.geojson"), (1.0, 1.0))
        else:
            raise SystemExit(f"unknown input {name}")
    return made


def _stages(r: dict) -> str:
    """The build's stage seconds from its JSON, and its progress lines' arrival times."""
    if r["json"] is None:
        return f"exit {r['code']} after {r['seconds']:.1f} s"
    parts = [f"{k} {v:.2f}" for k, v in r["json"]["seconds"].items() if k != "total"]
    return ", ".join(parts)


def profile(names: list[str], timeout: float) -> None:
    print(
        "| input | vertices | cells | build s | build stages (s) | build peak RSS MiB |"
        " .cdtmap MB | set-init s | set-init peak RSS MiB |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (path, start) in inputs(Path(tmp), names).items():
            r = build_and_init(path, start, timeout)
            b, i = r["build"], r["init"]
            s = b["json"] or {}
            init_s = f"{i['seconds']:.1f} ({_stages(i)})" if i else "-"
            init_rss = f"{i['rss_mib']:.0f}" if i else "-"
            size = f"{r['cdtmap_bytes'] / 1e6:.1f}" if r["cdtmap_bytes"] else "-"
            print(
                f"| {name} | {s.get('vertices', '-')} | {s.get('cells', '-')} "
                f"| {b['seconds']:.1f} | {_stages(b)} | {b['rss_mib']:.0f} | {size} "
                f"| {init_s} | {init_rss} |",
                flush=True,
            )
            for t, line in b["stderr"]:
                print(f"    build {t:7.2f} s  {line}", file=sys.stderr)


TARGETS = {
    "speckle-1000": ("build <= 10 s, peak RSS <= 4 GB", 10.0),
    "speckle-2000": ("build <= 40 s, peak RSS <= 4 GB", 40.0),
    "star-50k": (".cdtmap <= 60 MB, build <= 30 s", 30.0),
}


def figures(names: list[str], timeout: float) -> None:
    print(
        "| input | vertices | build s | build stages (s) | build peak RSS MiB | .cdtmap MB "
        "| set-init s (stages), peak RSS | target | met |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (path, start) in inputs(Path(tmp), names).items():
            target, limit = TARGETS[name]
            r = build_and_init(path, start, timeout, init=name == "speckle-1000")
            b, i = r["build"], r["init"]
            ok = b["code"] == 0 and b["seconds"] <= limit
            if name.startswith("speckle"):
                ok = ok and b["rss_mib"] <= 4 * 1024
            size = r["cdtmap_bytes"] / 1e6 if r["cdtmap_bytes"] else None
            if name.startswith("star"):
                ok = ok and size is not None and size <= 60
            built = (
                f"{b['seconds']:.1f}"
                if b["code"] == 0
                else f"exit {b['code']} at {b['seconds']:.0f}"
            )
            init = "-"
            if i is not None:
                init = f"{i['seconds']:.1f} ({_stages(i)}), {i['rss_mib']:.0f} MiB"
            print(
                f"| {name} | {(b['json'] or {}).get('vertices', '-')} | {built} | {_stages(b)} "
                f"| {b['rss_mib']:.0f} | "
                f"{'-' if size is None else f'{size:.1f}'} | {init} | {target} | "
                f"{'yes' if ok else 'no'} |",
                flush=True,
            )


#: issue #24: set-init seconds and peak RSS (MiB) at most, None for an input shown alongside
SETINIT_TARGETS = {
    "circle-10k": (10.0, 1024),
    "star-10k": (10.0, 1024),
    "circle-50k": (60.0, 3 * 1024),
    "circle-20k": None,
    "circle-40k": None,
    "star-20k": None,
    "star-40k": None,
    "speckle-2000": None,
}
#: issue #24: peak RSS may grow at most this much as the vertices double (circles, stars)
DOUBLING_GROWTH = 2.5


def _doubled_from(name: str) -> str | None:
    """The input of half the vertices, for circle-Nk and star-Nk (circle-20k: circle-10k)."""
    kind, _, size = name.partition("-")
    if kind not in ("circle", "star") or not size.endswith("k") or int(size[:-1]) % 2:
        return None
    return f"{kind}-{int(size[:-1]) // 2}k"


def setinit_figures(names: list[str], timeout: float) -> None:
    print(
        "| input | vertices | pieces | set-init s (stages) | peak RSS MiB | x per doubling "
        "| target | met |"
    )
    print("|---|---|---|---|---|---|---|---|")
    rss: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (path, start) in inputs(Path(tmp), names).items():
            r = build_and_init(path, start, timeout)
            b, i = r["build"], r["init"]
            vertices = (b["json"] or {}).get("vertices", "-")
            target = SETINIT_TARGETS.get(name)
            want = "-" if target is None else f"<= {target[0]:g} s, <= {target[1]} MiB"
            if i is None or i["code"] != 0:
                why = f"build exit {b['code']}" if i is None else f"exit {i['code']}"
                seconds = b["seconds"] if i is None else i["seconds"]
                peak = b["rss_mib"] if i is None else i["rss_mib"]
                print(
                    f"| {name} | {vertices} | - | {why} after {seconds:.1f} | {peak:.0f} "
                    f"| - | {want} | no |"
                )
                continue
            rss[name] = i["rss_mib"]
            met, growth = "-", "-"
            if target is not None:
                met = "yes" if i["seconds"] <= target[0] and i["rss_mib"] <= target[1] else "no"
            half = _doubled_from(name)
            if half in rss:
                ratio = rss[name] / rss[half]
                growth = f"{ratio:.2f}"
                want, met = f"<= {DOUBLING_GROWTH}x", "yes" if ratio <= DOUBLING_GROWTH else "no"
            print(
                f"| {name} | {vertices} | {i['json']['pieces']} | {i['seconds']:.1f} "
                f"({_stages(i)}) | {i['rss_mib']:.0f} | {growth} | {want} | {met} |",
                flush=True,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", action="store_true", help="the per-stage table instead")
    ap.add_argument(
        "--set-init", action="store_true", help="issue #24's set-init table on fans instead"
    )
    ap.add_argument(
        "--inputs",
        nargs="*",
        default=None,
        help="inputs (speckle-N, star-Nk, circle-Nk, squares-Nk); default: the issue's (with "
        "--profile: speckle-1000, star-10k, star-20k, star-50k, squares-10k); the figures "
        "take those of the issue's targets only",
    )
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per command")
    ap.add_argument("--mem-limit", type=float, default=8.0, help="GiB of address space a command")
    a = ap.parse_args()
    MEM_LIMIT[0] = int(a.mem_limit * (1 << 30))
    if a.set_init:
        setinit_figures(a.inputs or list(SETINIT_TARGETS), a.timeout)
    elif a.profile:
        profile(
            a.inputs or ["speckle-1000", "star-10k", "star-20k", "star-50k", "squares-10k"],
            a.timeout,
        )
    else:
        figures([n for n in a.inputs or TARGETS if n in TARGETS], a.timeout)


if __name__ == "__main__":
    main()
