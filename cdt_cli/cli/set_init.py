"""cdt set-init: SetInit for one start -> a .cdtinit file of exact encoding sets."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from cdt_cli.cli.options import JSON, output_path, parse_point, print_json, print_table


def set_init(
    map_file: Path = typer.Argument(..., metavar="MAP", help="A .cdtmap file from build-map."),
    start: tuple[str, str] = typer.Option(
        ..., metavar="X Y", help="Start point, in the map's frame."
    ),
    output: Path = typer.Option(..., "--output", "-o", help="The .cdtinit file to write."),
    snap: bool = typer.Option(
        False, help="Move a start outside free space to the nearest free point (and say so)."
    ),
    json_out: bool = JSON,
) -> None:
    """Compute the optimal encoding set of every cutline for a start (SetInit)."""
    import sys

    from cdt_cli.api import load_map

    output_path(output, ".cdtinit", inputs=(map_file,))
    xy = parse_point(start, "--start")
    t0 = time.perf_counter()
    m = load_map(map_file)
    t_load = time.perf_counter() - t0
    init = m.set_init(xy, snap=snap)
    t1 = time.perf_counter()
    init.save(output)
    s = init.stats
    moved = s.get("snapped_from")
    if moved is not None:
        print(
            f"cdt: start ({moved[0]:g}, {moved[1]:g}) is not free; snapped to "
            f"({init.start[0]:g}, {init.start[1]:g})",
            file=sys.stderr,
        )
    seconds = {"load": t_load, "set_init": s["seconds"], "write": time.perf_counter() - t1}
    summary = {
        "output": str(output),
        "start": list(init.start),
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
    print_table(
        f"{output}: start ({init.start[0]:g}, {init.start[1]:g})",
        [
            ("roots settled", s["roots_settled"]),
            ("encoding-set pieces", s["pieces"]),
            ("distinct encodings kept", s["encodings"]),
            ("windows propagated", s["windows"]),
            *((f"time {k} (ms)", round(v * 1e3, 2)) for k, v in seconds.items()),
        ],
    )
