"""cdt export: a .cdtmap's free space, cells and cutlines as GeoJSON."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from cdt_cli.cli.options import map_files, output_path
from cdt_cli.cli.params import output_option


def export(
    file: Annotated[Path, typer.Argument(metavar="FILE", help="A .cdtmap file.")],
    output: Annotated[Path, output_option("The .geojson file to write.")],
) -> None:
    """Write the free space (role "free"), cells ("cell") and cutlines ("cutline") as GeoJSON,
    in the map's CRS (lon/lat for a lon/lat map, with a crs member naming it)."""
    from cdt_cli.api import load_map
    from cdt_cli.io.container import atomic_write_bytes
    from cdt_cli.io.geojson_export import topology_to_geojson

    output_path(output, (".geojson", ".json"), inputs=(file,))
    m = load_map(file)
    output_path(output, (".geojson", ".json"), inputs=map_files(m))
    data = json.dumps(topology_to_geojson(m.topology, m.frame, m.crs)).encode()
    atomic_write_bytes(output, data)
    print(f"{output}: {m.topology.n_cells} cells, {m.topology.n_cutlines} cutlines")
