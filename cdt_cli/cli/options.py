"""Options and helpers shared by the subcommands: points, output paths, progress, printing."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from cdt_cli.errors import CdtError


def __getattr__(name: str):
    """``QUIET`` and ``JSON``: typer options for the typer commands. Made on first use so that
    the argparse commands (the query path above all) never import typer."""
    if name not in ("QUIET", "JSON"):
        raise AttributeError(name)
    import typer

    if name == "QUIET":
        return typer.Option(False, "--quiet", "-q", help="No progress messages on stderr.")
    return typer.Option(False, "--json", help="Print the summary as one JSON object.")


class ArgParser(argparse.ArgumentParser):
    """argparse for the commands that take repeated ``--goal X Y`` (typer cannot), with cdt's
    error style: one line on stderr, exit code 2."""

    def __init__(self, prog: str, description: str) -> None:
        super().__init__(
            prog=prog,
            description=description,
            allow_abbrev=False,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )

    def error(self, message: str) -> None:
        raise CdtError(f"{self.prog.removeprefix('cdt ')}: {message} (see {self.prog} --help)")


def add_goal_option(p, help: str) -> None:
    """``--goal X Y``, repeatable (values are parsed later with ``parse_point``)."""
    p.add_argument("--goal", nargs=2, action="append", default=[], metavar=("X", "Y"), help=help)


def parse_point(values: tuple[str, str] | list[str], what: str) -> tuple[float, float]:
    """Two numbers from the command line, finite, or a CdtError naming the option."""
    try:
        x, y = (float(v) for v in values)
    except (TypeError, ValueError):
        raise CdtError(
            f"{what} must be two numbers X Y, got {' '.join(map(str, values))}"
        ) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise CdtError(f"{what} must be finite, got {x} {y}")
    return x, y


def output_path(path: Path, suffix: str | None = None) -> Path:
    """An output file whose folder exists (checked before any work is done)."""
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise CdtError(f"output folder {folder} does not exist")
    if path.is_dir():
        raise CdtError(f"output {path} is a folder, not a file")
    if suffix and path.suffix.lower() != suffix:
        raise CdtError(f"output {path} should end in {suffix}")
    return path


def progress_printer(quiet: bool):
    """A progress callback writing one line per stage to stderr (None when quiet)."""
    if quiet:
        return None

    def report(message: str) -> None:
        print(f"cdt: {message}...", file=sys.stderr, flush=True)

    return report


def print_json(obj: object) -> None:
    print(json.dumps(obj, allow_nan=False, default=_plain))


def _plain(obj: object) -> object:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


def print_table(title: str, rows: list[tuple[str, object]]) -> None:
    """Aligned 'name  value' lines for people."""
    print(title)
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        if isinstance(v, float):
            v = f"{v:.6g}"
        print(f"  {k:<{width}}  {v}")
