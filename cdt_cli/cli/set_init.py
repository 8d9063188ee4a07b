"""cdt set-init: SetInit for one start (or several) -> a .cdtinit file of exact encoding sets.

Parsed with argparse because ``--start X Y`` repeats: several starts give one init whose
answers are the distance to the nearest of them, each naming its source.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from cdt_cli.cli.options import ArgParser, output_path, parse_point, print_json, print_table
from cdt_cli.errors import CdtError

HELP = """Compute the optimal encoding set of every cutline for a start (SetInit).

Give --start more than once for one init from several sources: each answer is the distance to
the nearest start, and get-goal names it ("source": k, k counting from 0)."""


def parser() -> argparse.ArgumentParser:
    p = ArgParser("cdt set-init", HELP)
    p.add_argument("map_file", metavar="MAP", type=Path, help="A .cdtmap file from build-map.")
    p.add_argument(
        "--start",
        nargs=2,
        action="append",
        default=[],
        metavar=("X", "Y"),
        help="Start point, in the map's frame (repeat for several sources).",
    )
    p.add_argument("--output", "-o", type=Path, required=True, help="The .cdtinit file to write.")
    p.add_argument(
        "--snap",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="Move a start outside free space to the nearest free point (and say so).",
    )
    p.add_argument(
        "--json", dest="json_out", action="store_true", help="Print the summary as JSON."
    )
    return p


def main(argv: list[str]) -> None:
    """Run ``cdt set-init`` with its arguments."""
    a = parser().parse_args(argv)
    if not a.start:
        raise CdtError("set-init: give --start X Y (see cdt set-init --help)")
    set_init(a.map_file, a.start, a.output, a.snap, a.json_out)


def set_init(
    map_file: Path, start: list[list[str]], output: Path, snap: bool, json_out: bool
) -> None:
    """SetInit from the start(s), written to ``output``; a summary on stdout."""
    from cdt_cli.api import load_map

    output_path(output, ".cdtinit", inputs=(map_file,))
    points = [parse_point(s, "--start") for s in start]
    t0 = time.perf_counter()
    m = load_map(map_file)
    t_load = time.perf_counter() - t0
    init = m.set_init(points[0] if len(points) == 1 else points, snap=snap)
    t1 = time.perf_counter()
    init.save(output)
    s = init.stats
    _say_snapped(s.get("snapped_from"), init)
    seconds = {"load": t_load, "set_init": s["seconds"], "write": time.perf_counter() - t1}
    starts = init.starts.tolist()
    summary = {
        "output": str(output),
        "start": list(init.start),
        **({"sources": starts} if len(points) > 1 else {}),
        "roots_settled": s["roots_settled"],
        "pieces": s["pieces"],
        "encodings": s["encodings"],
        "windows": s["windows"],
        "envelope_updates": s["envelope_updates"],
        "seconds": seconds,
    }
    if json_out:
        print_json(summary)
        return
    where = ", ".join(f"({x:g}, {y:g})" for x, y in starts)
    print_table(
        f"{output}: {'start' if len(starts) == 1 else f'{len(starts)} sources'} {where}",
        [
            ("roots settled", s["roots_settled"]),
            ("encoding-set pieces", s["pieces"]),
            ("distinct encodings kept", s["encodings"]),
            ("windows propagated", s["windows"]),
            *((f"time {k} (ms)", round(v * 1e3, 2)) for k, v in seconds.items()),
        ],
    )


def _say_snapped(moved, init) -> None:
    """One stderr line per start that --snap moved."""
    if moved is None:
        return
    items = moved.items() if isinstance(moved, dict) else [("0", moved)]
    for k, (x, y) in items:
        nx, ny = init.starts[int(k)].tolist()
        print(
            f"cdt: start ({x:g}, {y:g}) is not free; snapped to ({nx:g}, {ny:g})", file=sys.stderr
        )
