"""cdt cache list / clear: what the plan command has cached, and freeing it."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.cli.options import print_json
from cdt_cli.cli.params import Json
from cdt_cli.errors import point_text

CacheDir = Annotated[
    Path | None,
    typer.Option(
        "--cache-dir",
        metavar="DIR",
        help="Cache folder (default $XDG_CACHE_HOME/cdt or ~/.cache/cdt).",
    ),
]


def _root(cache_dir: Path | None) -> Path:
    from cdt_cli.cli.plan_cache import default_cache_dir

    return cache_dir if cache_dir is not None else default_cache_dir()


def human_size(n: int) -> str:
    """Bytes for people: 999 B, 1.5 kB, 12.3 MB."""
    if n < 1000:
        return f"{n} B"
    power = min(int(math.log10(n) // 3), 3)
    return f"{n / 1000**power:.1f} {('kB', 'MB', 'GB')[power - 1]}"


def _maps(n: int) -> str:
    return f"{n} cached map{'' if n == 1 else 's'}"


def human_age(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds / size:.0f} {unit} ago"
    return f"{max(seconds, 0):.0f} s ago"


def _options_text(options: dict | None) -> str:
    if not options:
        return "?"
    return " ".join(f"{k}={v}" for k, v in options.items() if v is not None) or "defaults"


def cache_list(cache_dir: CacheDir = None, json_out: Json = False) -> None:
    """List the cached maps: input, options, starts, size and age."""
    from cdt_cli.cli.plan_cache import list_entries

    root = _root(cache_dir)
    entries = list_entries(root, now=time.time())
    total = sum(e["size_bytes"] for e in entries)
    if json_out:
        print_json({"cache_dir": str(root), "entries": entries, "total_bytes": total})
        return
    print(f"{root}: {_maps(len(entries))}, {human_size(total)}")
    for e in entries:
        name = Path(e["input"]).name if e["input"] else "?"
        starts = ", ".join(point_text(s) for s in e["starts"] if s) or "none"
        print(
            f"  {name}  [{_options_text(e['options'])}]  {human_size(e['size_bytes'])}  "
            f"built {human_age(e['age_seconds'])}, last used {human_age(e['last_used_seconds'])}"
            f"\n    starts: {starts}"
        )


def cache_clear(cache_dir: CacheDir = None) -> None:
    """Delete every cached map and SetInit."""
    from cdt_cli.cli.plan_cache import clear

    root = _root(cache_dir)
    removed, freed = clear(root)
    print(f"{root}: removed {_maps(removed)}, freed {human_size(freed)}")


def app() -> typer.Typer:
    """``cdt cache``: its subcommands."""
    group = typer.Typer(
        help="The cache of built maps and SetInits used by cdt plan.",
        no_args_is_help=True,
        rich_markup_mode=None,
    )
    group.command("list")(cache_list)
    group.command("clear")(cache_clear)
    return group
