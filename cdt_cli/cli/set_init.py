"""cdt set-init: SetInit for one start (or several) -> a .cdtinit file of exact encoding sets.

``--start X Y`` repeats: several starts give one init whose answers are the distance to the
nearest of them, each naming its source.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Annotated

from cdt_cli.budget import DEFAULT_MAX_PIECES
from cdt_cli.cli.options import map_files, output_path, print_json, print_table, progress_printer
from cdt_cli.cli.params import Json, MapArg, MaxPieces, Quiet, Snap, Starts, output_option
from cdt_cli.errors import point_text


def set_init(
    map_file: MapArg,
    start: Starts,
    output: Annotated[Path, output_option("The .cdtinit file to write.")],
    snap: Snap = False,
    max_pieces: MaxPieces = DEFAULT_MAX_PIECES,
    quiet: Quiet = False,
    json_out: Json = False,
) -> None:
    """Compute the optimal encoding set of every cutline for a start (SetInit).

    Give --start more than once for one init from several sources: each answer is the distance
    to the nearest start, and get-goal names it ("source": k, k counting from 0).
    """
    from cdt_cli.api import load_map

    output_path(output, ".cdtinit", inputs=(map_file,))
    points = list(start)
    with progress_printer(quiet) as progress:
        t0 = time.perf_counter()
        progress(f"loading {map_file.name}")
        m = load_map(map_file)
        output_path(output, ".cdtinit", inputs=map_files(m))
        t_load = time.perf_counter() - t0
        progress(f"SetInit from {len(points)} starts" if len(points) > 1 else "SetInit")
        init = m.set_init(
            points[0] if len(points) == 1 else points, snap=snap, max_pieces=max_pieces
        )
        t1 = time.perf_counter()
        progress(f"writing {output.name}")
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
    if quiet:
        return
    where = ", ".join(point_text(p) for p in starts)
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
            f"cdt: start {point_text((x, y))} is not free; snapped to {point_text((nx, ny))}",
            file=sys.stderr,
        )
