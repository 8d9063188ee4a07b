"""Robot radius: inflated builds next to uninflated ones, and the measurements behind the
choices in docs/dissection.md (raster inflation against a GEOS offset; CDT against GEOS and
Triangle as triangulators).

Run from the repo root:

    python bench/bench_inflate.py [--repeat 5]   # bundled maps: median build time per radius
    python bench/bench_inflate.py --sweep        # every map here and in ../shared/maps, every
                                                 # radius: failures, exact clearance check
    python bench/bench_inflate.py --offset       # raster inflation against a GEOS offset
    python bench/bench_inflate.py --triangulators  # CDT, GEOS, Triangle (if installed)

Radii are 0.5, 1, 2, 3 and 5 px; for ROS YAML maps 1, 2 and 4 resolutions, in metres, as a
user passes them to ``cdt build-map --inflate``. Times are medians after one warm-up run.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from unittest import mock

import numpy as np
import shapely
from bench_dissection import median_time

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "maps"  # set by --shared
# every bundled map as build-map reads it: the images and ROS YAMLs under maps/
BUNDLED = sorted(
    str(p.relative_to(ROOT / "maps"))
    for p in (ROOT / "maps").rglob("*")
    if p.suffix in (".png", ".yaml")
)
REAL = [
    "real/ros/willow_garage/willow-2010-02-18-0.10.yaml",
    "real/ros/nav2_bringup/warehouse.pgm",
    "real/ros/ogm2pgbm/museum.yaml",
    "real/movingai/sc1/AcrosstheCape.map",
    "real/movingai/dao/brc202d.map",
    "real/movingai/bgmaps/AR0500SR.map",
    "real/movingai/street/Milan_1_1024.map",
    "real/movingai/mazes/maze512-1-0.map",
    "authors/THPP/realmap.png",
]
PIXEL_RADII = [0.5, 1.0, 2.0, 3.0, 5.0]
YAML_RADII = [1.0, 2.0, 4.0]  # in resolutions
SUFFIXES = {".yaml", ".pgm", ".png", ".map"}


def pixel_maps():
    """(path, blocked mask in the pixel frame) of the bundled maps and the real ones present."""
    from cdt_cli.io.readers import read_source

    for path in [ROOT / "maps" / n for n in BUNDLED] + [SHARED / n for n in REAL]:
        if path.exists():
            yield path, read_source(path, frame="pixel").occupied


def label(path: Path) -> str:
    for base in (ROOT / "maps", SHARED):
        if path.is_relative_to(base):
            return str(path.relative_to(base))
    return str(path)


def radii_px(path: Path) -> list[float]:
    return YAML_RADII if path.suffix == ".yaml" else PIXEL_RADII


def median_ms(fn, repeat: int) -> float:
    return 1000 * median_time(fn, repeat)


def build_table(repeat: int) -> None:
    """Median build time (polygons + dissection) of each bundled map per radius."""
    from cdt_cli.build import build_topology
    from cdt_cli.io.readers import read_source

    radii = [0.0, *PIXEL_RADII]
    print("| map | W x H | " + " | ".join(f"R={r:g} px ms (cells)" for r in radii) + " |")
    print("|---|---|" + "---|" * len(radii))
    for name in BUNDLED:
        src = read_source(ROOT / "maps" / name)
        per_m = src.frame.length_to_pixels(1.0)
        cols = []
        for r in radii:
            topo = build_topology(src, inflate=r / per_m)[0]
            ms = median_ms(lambda s=src, i=r / per_m: build_topology(s, inflate=i), repeat)
            cols.append(f"{ms:.0f} ({topo.n_cells})")
        h, w = src.occupied.shape
        print(f"| {name} | {w} x {h} | " + " | ".join(cols) + " |", flush=True)


def sweep_one(path: Path, check: bool) -> None:
    """Build one map at every radius as build-map does; print one JSON line per build."""
    from cdt_cli.build import build_topology
    from cdt_cli.geometry.polygons import NoRoomError, free_space_from_mask
    from cdt_cli.io.readers import read_source

    src = read_source(path)
    per_m = src.frame.length_to_pixels(1.0)
    pixel = read_source(path, frame="pixel").occupied if path.suffix == ".yaml" else src.occupied
    if check:
        sys.path.insert(0, str(ROOT / "tests"))
        from test_inflate import assert_clear_of_blocked
    for r in [0.0, *radii_px(path)]:
        row = {"map": str(path), "radius_px": r}
        t0 = time.perf_counter()
        try:
            topo, _, _ = build_topology(src, inflate=r / per_m)
            row.update(ok=True, cells=topo.n_cells)
        except NoRoomError as e:  # a refusal that names the largest radius that fits
            row.update(ok=True, no_room=e.largest)
        except Exception as e:  # noqa: BLE001 - recorded, not hidden
            row.update(ok=False, error=f"{type(e).__name__}: {e}")
        row["ms"] = round(1000 * (time.perf_counter() - t0), 1)
        if check and row["ok"] and "no_room" not in row:
            try:
                assert_clear_of_blocked(pixel, free_space_from_mask(pixel, inflate=r), r)
                row["clear"] = True
            except AssertionError as e:
                row["clear"] = False
                row["error"] = str(e)[:200]
        print(json.dumps(row), flush=True)


def sweep(check: bool, timeout: float) -> None:
    """Every map file in maps/ and ../shared/maps, each in its own process (a hung or
    exploding build is reported, not waited for)."""
    files = sorted(
        p
        for base in (ROOT / "maps", SHARED)
        if base.exists()
        for p in base.rglob("*")
        if p.suffix in SUFFIXES
    )
    failed = 0
    total = 0
    refused = []
    for path in files:
        flags = [] if check else ["--no-check"]
        cmd = [sys.executable, __file__, "--sweep-one", str(path), *flags]
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout).stdout
        except subprocess.TimeoutExpired as e:
            out = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            out += json.dumps({"map": str(path), "ok": False, "error": f"timeout {timeout} s"})
            out += "\n"
        for line in out.splitlines():
            row = json.loads(line)
            total += 1
            if "no_room" in row:
                refused.append(
                    f"{label(Path(row['map']))} R={row['radius_px']:g} px "
                    f"(fits: {row['no_room']:g} px)"
                )
            if not row["ok"] or row.get("clear") is False:
                failed += 1
                print(
                    f"FAIL {label(Path(row['map']))} R={row.get('radius_px')} px: "
                    f"{row.get('error')}",
                    flush=True,
                )
    print(f"refused, no room: {len(refused)}: " + "; ".join(refused))
    print(f"{total - failed} of {total} builds ok or refused for want of room ({len(files)} maps)")


def offset_table(repeat: int) -> None:
    """Raster inflation (free_space_from_mask) against a GEOS offset of the simplified
    polygons (the former method): time, vertices, failures, free area, clearance."""
    from cdt_cli.geometry.polygons import free_space_from_geometry, free_space_from_mask
    from cdt_cli.mesh.dissection import dissect

    sys.path.insert(0, str(ROOT / "tests"))
    from test_inflate import assert_clear_of_blocked

    print(
        "| map | R px | raster ms | raster vertices | raster area | raster outcome | GEOS ms "
        "| GEOS vertices | GEOS area | GEOS outcome |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path, occ in pixel_maps():
        h, w = occ.shape
        simplified = shapely.MultiPolygon(free_space_from_mask(occ))
        for r in (1.0, 2.0, 5.0):

            def raster(r=r, occ=occ):
                return free_space_from_mask(occ, inflate=r)

            def offset(r=r, simplified=simplified):
                return free_space_from_geometry(simplified, inflate=r)

            cols = []
            for fn in (raster, offset):
                try:
                    polys = fn()
                    ms = median_ms(fn, repeat)
                    verts = int(shapely.get_num_coordinates(np.asarray(polys)).sum())
                    area = float(shapely.area(np.asarray(polys)).sum())
                    outcome = "ok"
                    try:
                        dissect(polys, (0.0, 0.0, float(w), float(h)))
                    except Exception as e:  # noqa: BLE001
                        outcome = f"dissect fails: {str(e)[:60]}"
                    try:
                        assert_clear_of_blocked(occ, polys, r)
                    except AssertionError:
                        outcome += ", closer than R"
                    cols += [f"{ms:.0f}", str(verts), f"{area:.0f}", outcome]
                except Exception as e:  # noqa: BLE001
                    cols += ["-", "-", "-", f"{type(e).__name__}: {str(e)[:60]}"]
            print(f"| {label(path)} | {r:g} | " + " | ".join(cols) + " |", flush=True)


def _geos_triangles(b) -> np.ndarray:
    """GEOS's constrained Delaunay triangulation (the former default), retried normalised."""
    cut = np.flatnonzero(b.noded_rid[1:] != b.noded_rid[:-1]) + 1
    ring_xy = np.split(b.noded_xy, cut)
    ring_poly = b.noded_ring_poly[b.noded_rid[np.r_[0, cut]]].tolist()
    polys = []
    for k in np.unique(ring_poly):
        rings = [xy for xy, p in zip(ring_xy, ring_poly, strict=True) if p == k]
        polys.append(shapely.Polygon(rings[0], rings[1:]))
    polys = np.asarray(polys, dtype=object)
    try:
        tris = shapely.constrained_delaunay_triangles(polys)
    except shapely.errors.GEOSException:
        tris = shapely.constrained_delaunay_triangles(shapely.normalize(polys))
    return shapely.get_coordinates(shapely.get_parts(tris)).reshape(-1, 4, 2)[:, :3]


def _triangle_triangles(b) -> np.ndarray:
    """Shewchuk's Triangle (non-commercial licence: measured only, never a dependency)."""
    import triangle

    from cdt_cli.mesh.dissection import _coord_ids, _links

    vid, uniq = _coord_ids(b.noded_xy)
    nxt, _ = _links(b.noded_rid)
    seeds = shapely.get_coordinates(shapely.point_on_surface(b.polygons))
    regions = np.column_stack([seeds, np.arange(1, len(seeds) + 1), np.zeros(len(seeds))])
    out = triangle.triangulate(
        {"vertices": uniq, "segments": np.stack([vid, vid[nxt]], axis=1), "regions": regions},
        "pAQ",
    )
    if len(out["vertices"]) != len(uniq):
        raise RuntimeError("Triangle added vertices")
    return uniq[out["triangles"][out["triangle_attributes"][:, 0] > 0.5]]


def _with_triangles(make):
    """A replacement for dissection._triangulate built on another triangulator."""
    from cdt_cli.mesh import dissection

    def triangulate(b):
        xy = make(b)
        ccw = dissection._cross(xy[:, 0], xy[:, 1], xy[:, 2]) > 0
        xy[~ccw] = xy[~ccw][:, ::-1]
        inward = xy.mean(axis=1, keepdims=True) - xy
        return dissection._locate_corners(b, xy.reshape(-1, 2), inward.reshape(-1, 2)).reshape(
            -1, 3
        )

    return triangulate


def triangulator_table(repeat: int) -> None:
    """Dissection time and cells after Hertel-Mehlhorn with each triangulator."""
    from cdt_cli.geometry.polygons import NoRoomError, free_space_from_mask
    from cdt_cli.mesh import dissection

    makers = {"CDT": None, "GEOS": _geos_triangles, "Triangle": _triangle_triangles}
    try:
        import triangle  # noqa: F401
    except ImportError:
        del makers["Triangle"]
    print("| map | radius px | vertices | " + " | ".join(f"{k} ms (cells)" for k in makers) + " |")
    print("|---|---|---|" + "---|" * len(makers))
    for path, occ in pixel_maps():
        h, w = occ.shape
        for r in (0.0, 2.0):
            try:
                polys = free_space_from_mask(occ, inflate=r)
            except NoRoomError:
                continue
            verts = int(shapely.get_num_coordinates(np.asarray(polys)).sum())
            cols = []
            for make in makers.values():
                patch = (
                    mock.patch.object(dissection, "_triangulate", _with_triangles(make))
                    if make
                    else mock.patch.object(dissection, "_triangulate", dissection._triangulate)
                )
                with patch:

                    def run(polys=polys, box=(0.0, 0.0, float(w), float(h))):
                        return dissection.dissect(polys, box)

                    try:
                        cells = run().n_cells
                        cols.append(f"{median_ms(run, repeat):.0f} ({cells})")
                    except Exception as e:  # noqa: BLE001
                        cols.append(f"fails: {type(e).__name__}")
            print(f"| {label(path)} | {r:g} | {verts} | " + " | ".join(cols) + " |", flush=True)


def main() -> None:
    global SHARED
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sweep", action="store_true")
    ap.add_argument("--sweep-one", type=Path)
    ap.add_argument("--no-check", action="store_true", help="sweep without the exact check")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per map (sweep)")
    ap.add_argument("--offset", action="store_true")
    ap.add_argument("--triangulators", action="store_true")
    ap.add_argument("--shared", type=Path, default=SHARED, help="the shared maps folder")
    a = ap.parse_args()
    SHARED = a.shared
    if a.sweep_one:
        sweep_one(a.sweep_one, not a.no_check)
    elif a.sweep:
        sweep(not a.no_check, a.timeout)
    elif a.offset:
        offset_table(a.repeat)
    elif a.triangulators:
        triangulator_table(a.repeat)
    else:
        build_table(a.repeat)


if __name__ == "__main__":
    main()
