"""cdt info: describe a .cdtmap or .cdtinit file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.cli.options import print_json, print_table
from cdt_cli.cli.params import Json
from cdt_cli.errors import point_text
from cdt_cli.geometry.frame import Frame
from cdt_cli.io.cdtmap import VERSION


def info(
    file: Annotated[Path, typer.Argument(metavar="FILE", help="A .cdtmap or .cdtinit file.")],
    json_out: Json = False,
) -> None:
    """Describe a map or init file: where it came from, what it holds."""
    from cdt_cli.io.container import read_document

    if file.suffix.lower() == ".cdtinit":
        from cdt_cli.io.cdtinit import load_init

        doc = load_init(file)
        a = doc.arrays
        d = {
            "file": str(file),
            "format": doc.header["format"],
            "version": doc.header["version"],
            "start": _init_start(doc),
            "map": doc.meta.get("map_path"),
            "roots_reached": int((a["g"] < float("inf")).sum()),
            "pieces": len(a["piece_t"]),
            "candidates": len(a["cand_table"]),
            "stats": doc.meta.get("stats", {}),
        }
        title = f"{file}: SetInit for start {point_text(d['start'])}"
    else:
        from cdt_cli.api import load_map

        m = load_map(file)
        doc = read_document(file, format="cdtmap", max_version=VERSION)
        meta = m.meta
        d = {
            "file": str(file),
            "format": doc.header["format"],
            "version": doc.header["version"],
            "created_by": doc.header.get("created_by"),
            "source": meta.get("source"),
            "params": meta.get("params"),
            "frame": m.frame.to_dict(),
            **({"crs": m.crs.describe()} if m.crs else {}),
            "bounds": list(m.user_bounds),
            **meta.get("summary", {}),
        }
        title = f"{file}: map of {d.get('cells')} convex cells"
    if json_out:
        print_json(d)
        return
    rows = [(k, v) for k, v in d.items() if k not in ("file",)]
    print_table(title, rows)


def _init_start(doc) -> list[float]:
    """The init's start in its map's frame (the file stores it in the map's local frame)."""
    xy = Frame.from_dict(doc.meta.get("frame", {})).to_frame(doc.arrays["start"])
    if doc.meta.get("crs"):
        from cdt_cli.io.crs import map_crs

        xy = map_crs(doc.meta["crs"]).inverse(xy)
    return xy.tolist()
