"""cdt export writes OGC-valid geometry on every bundled map (GIS tools read what cdt writes).

A free-space ring that touches itself at a pinch must come out as a shell with a hole touching
it (or as polygons meeting at a point), as GEOS makes it valid; shapely's is_valid is the judge.
The regions must not change: the free features' area equals the cells' area.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import shapely
import shapely.geometry as sg
from cli_run import run_cli

import cdt_cli
from cdt_cli.io.geojson_export import topology_to_geojson

REPO = Path(__file__).resolve().parents[1]
ROS = REPO / "tests" / "data" / "ros"
BUNDLED = sorted(
    [
        *(REPO / "maps").glob("*.png"),
        *(REPO / "maps" / "real").glob("*/*.png"),
        *(REPO / "maps" / "real").glob("*/*.yaml"),
        *(p for p in ROS.rglob("*.yaml") if "pr434_office" not in p.parts),
        ROS / "willow_garage" / "willow-full.pgm",  # no YAML of its own
        ROS / "turtlebot3" / "pr434_office" / "map_office_raw.pgm",  # its YAMLs name lost paths
    ]
)
# maps whose free space touches itself at a corner (found invalid before the fix)
PINCHED = [
    REPO / "maps" / "real" / "nav2_depot" / "depot.yaml",
    ROS / "aws_robomaker" / "bookstore" / "map.yaml",
    ROS / "willow_garage" / "willow-full.pgm",
]


def _check(m) -> None:
    doc = topology_to_geojson(m.topology, m.frame)
    free_area = cell_area = 0.0
    for f in doc["features"]:
        g = sg.shape(f["geometry"])
        assert g.is_valid, (f["properties"], shapely.is_valid_reason(g))
        role = f["properties"]["role"]
        if role == "free":
            free_area += g.area
            for p in getattr(g, "geoms", [g]):
                assert p.exterior.is_ccw and not any(r.is_ccw for r in p.interiors)
        elif role == "cell":
            cell_area += g.area
    assert free_area == pytest.approx(cell_area, rel=1e-9)


def test_the_bundled_maps_are_all_found():
    assert len(BUNDLED) >= 15 and all(p.is_file() for p in BUNDLED)
    assert set(PINCHED) <= set(BUNDLED)


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: str(p.relative_to(REPO)))
def test_every_exported_feature_is_valid(path):
    _check(cdt_cli.build_map(path))


@pytest.mark.parametrize("path", PINCHED, ids=lambda p: p.name)
def test_pixel_exact_pinches_are_valid(path):
    _check(cdt_cli.build_map(path, simplify=0))


def test_cdt_export_writes_valid_geometry_that_reads_back(tmp_path):
    source = PINCHED[0]
    assert run_cli("build-map", source, "-o", tmp_path / "d.cdtmap", "-q")[0] == 0
    code, _, err = run_cli("export", tmp_path / "d.cdtmap", "-o", tmp_path / "d.geojson")
    assert code == 0, err
    doc = json.loads((tmp_path / "d.geojson").read_text())
    assert all(sg.shape(f["geometry"]).is_valid for f in doc["features"])
    free = [f for f in doc["features"] if f["properties"]["role"] == "free"]
    assert any(len(f["geometry"]["coordinates"]) > 1 for f in free)  # holes kept
    back = cdt_cli.build_map(tmp_path / "d.geojson")
    area = sum(sg.shape(f["geometry"]).area for f in free)
    cells = topology_to_geojson(back.topology, back.frame)["features"]
    got = sum(sg.shape(f["geometry"]).area for f in cells if f["properties"]["role"] == "cell")
    assert got == pytest.approx(area, rel=1e-9)
