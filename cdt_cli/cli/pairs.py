"""cdt pairs: optimal paths for many (start, goal) pairs, grouped by start.

Pairs come from a file of ``sx,sy,gx,gy`` lines (or stdin) or from a MovingAI scenario
(``.scen``, whose coordinates are cell corners of the pixel frame, and whose map name and size
must be the map's unless ``--force``). They are read and answered in chunks of ``CHUNK`` rows
(memory stays flat however many there are; a start whose rows fall in two chunks is answered
in each); a start with few goals in a chunk gets point-to-point searches, one with many a
SetInit (planning/pairs.py). Rows come out in input order, each with its start; progress goes to
stderr as build-map's (each chunk a stage, shown when it takes over a second); exit codes as
get-goal (3: some unreachable, 4: some not free; 2 when a start's SetInit passed
``--max-pieces``, whose rows say so). The goal options are get-goal's
(cli.params): ``--snap`` moves a start or goal outside free space to the nearest free point
before the pairs are grouped (the row says where it was given), ``--encoding`` adds each
path's cells.
"""

from __future__ import annotations

from collections.abc import Iterator
from enum import Enum
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from cdt_cli.budget import DEFAULT_MAX_PIECES, pieces_error
from cdt_cli.cli.get_goal import Outcome, _Writer
from cdt_cli.cli.options import (
    atomic_output,
    goal_lines,
    output_path,
    parse_point,
    progress_printer,
)
from cdt_cli.cli.params import (
    EXIT_CODES,
    WHOLE,
    AnswersFile,
    Encoding,
    Format,
    MapArg,
    PairsFormat,
    PairsMaxPieces,
    QuietGoals,
    Snap,
    output_format,
    usage_error,
)
from cdt_cli.errors import CdtError

HELP = f"""Answer many (start, goal) pairs: per start, point-to-point searches or one SetInit.

{EXIT_CODES.replace("goal", "pair")}"""

#: pairs read, answered and written at a time
CHUNK = 16384

Pair = tuple[tuple[float, float], tuple[float, float]]


class Method(str, Enum):
    """How a start's goals are answered (planning/pairs.py)."""

    auto = "auto"
    setinit = "setinit"
    p2p = "p2p"


def read_pairs(source: str) -> tuple[np.ndarray, np.ndarray]:
    """(starts, goals) from ``sx,sy,gx,gy`` lines (commas or spaces; '#' comments)."""
    return _arrays(list(iter_pairs(source)))


def iter_pairs(source: str) -> Iterator[Pair]:
    """The pairs of ``sx,sy,gx,gy`` lines, one at a time."""
    for where, n, text in goal_lines(source):
        parts = text.replace(",", " ").split()
        if len(parts) != 4:
            raise CdtError(f"{where}:{n}: expected 'sx,sy,gx,gy', got {text!r}")
        yield (
            parse_point(parts[:2], f"{where}:{n}: start"),
            parse_point(parts[2:], f"{where}:{n}: goal"),
        )


def read_scen(path: str, expect: tuple[str | None, int, int] | None = None):
    """(starts, goals) of a MovingAI scenario, in the pixel frame (x y taken as a corner)."""
    return _arrays(list(iter_scen(path, expect)))


def iter_scen(path: str, expect: tuple[str | None, int, int] | None = None) -> Iterator[Pair]:
    """The pairs of a MovingAI scenario, one at a time.

    A line is ``bucket map width height sx sy gx gy optimal`` (tab-separated); an optional
    ``version`` line heads the file. ``expect`` = (map file name or None, width, height): a
    line made for another map (another name, or another size) is an error.
    """
    for where, n, text in goal_lines(path, comments=False):  # a map name may hold '#'
        if n == 1 and text.split()[0].lower() == "version":
            continue
        fields = text.split("\t") if "\t" in text else text.split()
        if len(fields) != 9:
            raise CdtError(
                f"{where}:{n}: a scenario line has 9 fields "
                f"(bucket map width height sx sy gx gy optimal), got {len(fields)}"
            )
        if expect is not None:
            _check_scen_line(where, n, fields, expect)
        yield (
            parse_point(fields[4:6], f"{where}:{n}: start"),
            parse_point(fields[6:8], f"{where}:{n}: goal"),
        )


def _check_scen_line(where: str, n: int, fields: list[str], expect) -> None:
    name, width, height = expect
    given = Path(fields[1].replace("\\", "/")).name
    if name is not None and given != name:
        raise CdtError(
            f"{where}:{n}: the scenario is for map {given}, not {name} (--force to use it anyway)"
        )
    if fields[2:4] != [str(width), str(height)]:
        raise CdtError(
            f"{where}:{n}: the scenario is for a {fields[2]}x{fields[3]} map, this map is "
            f"{width}x{height} (--force to use it anyway)"
        )


def scen_expect(m) -> tuple[str | None, int, int]:
    """What a scenario line must say of map ``m``: its source's file name (when it was a
    MovingAI map) and its raster's width and height."""
    shape = m.meta.get("raster_shape")
    if not shape:
        raise CdtError("a .scen needs a map built from a raster (--force to use it anyway)")
    source = m.meta.get("source", {})
    name = Path(source["path"]).name if source.get("kind") == "movingai" else None
    return name, int(shape[1]), int(shape[0])


def _arrays(pairs: list) -> tuple[np.ndarray, np.ndarray]:
    if not pairs:
        raise CdtError("no pairs given")
    return (
        np.array([s for s, _ in pairs], dtype=np.float64),
        np.array([g for _, g in pairs], dtype=np.float64),
    )


def count_lines(source: str) -> int | None:
    """Lines of a regular file (an upper bound on its rows), None for stdin or a pipe."""
    if source == "-" or not Path(source).is_file():
        return None
    n = 0
    with open(source, "rb") as f:
        while block := f.read(1 << 20):
            n += block.count(b"\n")
    return n


def pairs(
    map_file: MapArg,
    pairs_file: Annotated[
        str | None,
        typer.Option(
            "--pairs",
            metavar="FILE|-",
            help="Pairs, one 'sx,sy,gx,gy' per line in the map's frame ('#' comments), - for "
            "stdin.",
        ),
    ] = None,
    scen_file: Annotated[
        str | None,
        typer.Option(
            "--scen",
            metavar="FILE.scen",
            help="A MovingAI scenario; its x y are corners of the map's pixel frame.",
        ),
    ] = None,
    fmt: PairsFormat = None,
    encoding: Encoding = False,
    snap: Snap = False,
    jobs: Annotated[
        int | None,
        typer.Option(
            "--jobs",
            metavar="N",
            click_type=WHOLE,
            help="Worker processes (default and at most: every core; 1: this process only).",
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            metavar="ADDRESS",
            help="Run the SetInits on a Dask cluster (tcp://HOST:PORT; waits "
            "CDT_SCHEDULER_TIMEOUT seconds, default 30, for a worker); needs cdt-cli[dask].",
        ),
    ] = None,
    method: Annotated[
        Method,
        typer.Option(
            "--method",
            help="auto: point-to-point searches for a start with few goals, a SetInit for one "
            "with many; or always one of them. The answers are the same.",
        ),
    ] = Method.auto,
    output: AnswersFile = None,
    force: Annotated[
        bool,
        typer.Option(
            "--force", show_default=False, help="Use a .scen made for another map name or size."
        ),
    ] = False,
    quiet: QuietGoals = False,
    max_pieces: PairsMaxPieces = DEFAULT_MAX_PIECES,
) -> None:
    if (pairs_file is None) == (scen_file is None):
        raise usage_error("give one of --pairs FILE or --scen FILE.scen")
    if jobs is not None and jobs < 1:
        raise usage_error(f"--jobs must be at least 1, got {jobs}")
    if output is not None:
        output_path(output, inputs=(map_file, pairs_file, scen_file))
    run_pairs(
        map_file,
        pairs_file,
        scen_file,
        output_format(fmt, output, Format.jsonl).value,
        jobs,
        scheduler,
        quiet,
        method.value,
        output,
        force,
        snap=snap,
        encoding=encoding,
        max_pieces=max_pieces,
    )


pairs.__doc__ = HELP


def run_pairs(
    map_file: Path,
    pairs_file: str | None,
    scen_file: str | None,
    fmt: str,
    jobs: int | None,
    scheduler: str | None,
    quiet: bool = False,
    method: str = "auto",
    output: Path | None = None,
    force: bool = False,
    *,
    snap: bool = False,
    encoding: bool = False,
    max_pieces: int = DEFAULT_MAX_PIECES,
) -> None:
    """Read the pairs chunk by chunk, answer each chunk, write its rows in input order; each
    chunk is a stage of the progress on stderr, as build-map's stages (shown when slow)."""
    from cdt_cli.api import load_map

    with progress_printer(quiet) as stages:
        stages(f"loading {map_file.name}")
        m = load_map(map_file)
        if scen_file is not None:
            rows = iter_scen(scen_file, None if force else scen_expect(m))
            source = scen_file
        else:
            rows = iter_pairs(pairs_file)
            source = pairs_file
        total = count_lines(source)
        of = f" of {total:,} lines" if total else ""
        outcome = Outcome(quiet, say=stages.note, budget=str(pieces_error(max_pieces)))
        done = 0
        with atomic_output(output) as out:
            writer = _Writer(Format(fmt), lead=("start",), encoding=encoding, out=out)
            complete = False
            try:
                for chunk in _chunks(rows, CHUNK):
                    stages(f"pairs {done + 1:,}-{done + len(chunk):,}{of}")
                    _answer_chunk(
                        m,
                        chunk,
                        writer,
                        outcome,
                        scen_file is not None,
                        snap,
                        encoding,
                        jobs=jobs,
                        scheduler=scheduler,
                        method=method,
                        max_pieces=max_pieces,
                    )
                    done += len(chunk)
                if done == 0:
                    raise CdtError("no pairs given")
                complete = True
            finally:
                writer.close(complete)
    outcome.exit()


def _answer_chunk(
    m,
    chunk: list[Pair],
    writer: _Writer,
    outcome: Outcome,
    scen: bool,
    snap: bool,
    encoding: bool,
    **how,
) -> None:
    """Answer one chunk of pairs (``how``: Map.pairs' jobs, scheduler, method, max_pieces)
    and write its rows, with where ``--snap`` moved a start or goal from."""
    starts, goals = _arrays(chunk)
    if scen:
        starts, goals = m.frame.to_frame(starts), m.frame.to_frame(goals)
    moved_starts, moved_goals = {}, {}
    if snap:
        starts, moved_starts = snapped(m, starts)
        goals, moved_goals = snapped(m, goals)
    for i, r in enumerate(m.pairs(starts, goals, **how)):
        outcome.note(r)
        d = r.to_json()
        if i in moved_goals:
            d["snapped_from"] = moved_goals[i]
        if i in moved_starts:
            d["start_snapped_from"] = moved_starts[i]
        if encoding and r.result.local_path is not None:
            d["encoding"] = _encoding(m, r.result.local_path)
        writer.write(d, r.turns)


def snapped(m, points: np.ndarray) -> tuple[np.ndarray, dict[int, list[float]]]:
    """``--snap``: each point outside free space moved to the nearest free point (map frame),
    and where each moved row's point was given."""
    out, moved, near = points.copy(), {}, {}
    for i in np.flatnonzero(m.locate(points) < 0).tolist():
        p = (float(points[i, 0]), float(points[i, 1]))
        if m.describe_point(p) is None:
            continue
        if p not in near:
            near[p] = m.snap(p)
        out[i], moved[i] = near[p], list(p)
    return out, moved


def _encoding(m, local_path) -> list[int]:
    from cdt_cli.planning.homotopy import cell_sequence

    return cell_sequence(m.topology, m.locator, local_path)


def _chunks(rows: Iterator[Pair], size: int) -> Iterator[list[Pair]]:
    chunk: list[Pair] = []
    for row in rows:
        chunk.append(row)
        if len(chunk) == size:
            yield chunk
            chunk = []
    if chunk:
        yield chunk
