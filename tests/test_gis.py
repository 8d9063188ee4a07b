"""GIS: fields georeferenced from the frame's scale, CRS-aware GeoJSON maps (lon/lat planned in
metres, a ``crs`` member, ``--crs``), GeoTIFF tags read back with tifffile, north-up pictures."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import cv2
import hypothesis.strategies as st
import numpy as np
import pytest
import tifffile
from cli_run import run_cli
from hypothesis import given, settings

import cdt_cli

UTM_ORIGIN = (500016.3683739329, 5000024.995574993)


@pytest.fixture(scope="module")
def utm_ros(tmp_path_factory):
    """The ROS map of issue 19, item 3: at UTM, resolution 0.1."""
    d = tmp_path_factory.mktemp("utm")
    img = np.full((60, 80), 254, np.uint8)
    img[10:50, 40] = 0
    img[20:25, 60:70] = 0
    cv2.imwrite(str(d / "u.pgm"), img)
    (d / "u.yaml").write_text(
        f"image: u.pgm\nresolution: 0.1\norigin: [{UTM_ORIGIN[0]!r}, {UTM_ORIGIN[1]!r}, 0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    m = cdt_cli.build_map(d / "u.yaml")
    m.save(d / "u.cdtmap")
    init = m.set_init((UTM_ORIGIN[0] + 1.05, UTM_ORIGIN[1] + 1.05))
    init.save(d / "u.cdtinit")
    return d, init


def _centres_equal_get_goal(init, field, origin, step, rows, cols) -> None:
    """``field[r, c]`` is ``get_goal`` at origin + (c + 0.5, r + 0.5) * step, bit for bit."""
    for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
        x, y = origin[0] + (c + 0.5) * step[0], origin[1] + (r + 0.5) * step[1]
        res = init.get_goal((x, y))
        want = res.length if res.reachable else np.inf
        assert field[r, c] == want, (r, c)


def test_utm_ros_field_step_is_the_frame_scale(utm_ros, tmp_path):
    d, init = utm_ros
    g = init.field_grid()
    assert g["step"] == [0.1, -0.1]
    assert g["origin"] == [UTM_ORIGIN[0], UTM_ORIGIN[1] + 60 * 0.1]
    assert init.field_grid(scale=2)["step"] == [0.1 * 0.5, -0.1 * 0.5]
    field = init.distance_field(dtype=np.float64)
    rows, cols = np.indices(field.shape)[:, ::4, ::4].reshape(2, -1)
    _centres_equal_get_goal(init, field, g["origin"], g["step"], rows, cols)
    assert run_cli("distance-field", d / "u.cdtinit", "-o", tmp_path / "f.npy")[0] == 0
    assert run_cli("distance-field", d / "u.cdtinit", "-o", tmp_path / "f.tif")[0] == 0
    side = json.loads((tmp_path / "f.npy.json").read_text())
    assert side["step"] == [0.1, -0.1] and side["origin"] == g["origin"]
    with tifffile.TiffFile(tmp_path / "f.tif") as tif:
        tags = {t.code: t.value for t in tif.pages[0].tags.values()}
    assert tags[33550][:2] == (0.1, 0.1)
    assert tags[33922][3:5] == tuple(g["origin"])


def _ring(x0, y0, x1, y1):
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def _write_map(path, boundary, obstacles, crs=None, z=False):
    def poly(c):
        return [[[*p, 12.5] if z else p for p in r] for r in c]

    features = [("boundary", boundary), *(("obstacle", o) for o in obstacles)]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": role},
                "geometry": {"type": "Polygon", "coordinates": poly(c)},
            }
            for role, c in features
        ],
    }
    if crs is not None:
        doc["crs"] = {"type": "name", "properties": {"name": crs}}
    path.write_text(json.dumps(doc))
    return path


LON0, LAT0, D = -8.62, 41.14, 0.012  # about 1 km by 1.3 km in Porto
LONLAT_OBSTACLES = [
    _ring(LON0 + 0.004, LAT0 + 0.002, LON0 + 0.006, LAT0 + 0.010),
    _ring(LON0 + 0.008, LAT0 + 0.000, LON0 + 0.009, LAT0 + 0.007),
]


@pytest.fixture(scope="module", params=["member", "option"])
def lonlat(request, tmp_path_factory):
    """A lon/lat map, its CRS named by the file's crs member or by ``crs=``."""
    d = tmp_path_factory.mktemp("ll")
    member = "urn:ogc:def:crs:OGC:1.3:CRS84" if request.param == "member" else None
    src = _write_map(
        d / "ll.geojson", _ring(LON0, LAT0, LON0 + D, LAT0 + D), LONLAT_OBSTACLES, member
    )
    m = cdt_cli.build_map(src, crs=None if member else "lonlat")
    return m, m.set_init((LON0 + 0.001, LAT0 + 0.006))


def test_lonlat_lengths_are_geodesic_metres(lonlat):
    from pyproj import Geod

    m, init = lonlat
    geod = Geod(ellps="WGS84")
    assert m.crs.geographic and m.units == "m" and m.crs.distortion < 1e-6
    rng = np.random.default_rng(3)
    goals = np.column_stack([LON0 + rng.uniform(0, D, 200), LAT0 + rng.uniform(0, D, 200)])
    checked = straight = 0
    for res in init.get_goals(goals):
        if not res.reachable:
            continue
        path = np.asarray(res.path)
        # in lon/lat: starts at the start, ends at the goal as given, inside the map's box
        assert np.array_equal(path[-1], res.goal)
        assert np.allclose(path[0], init.start, rtol=0, atol=1e-12)
        assert (path[:, 0] >= LON0 - 1e-9).all() and (path[:, 0] <= LON0 + D + 1e-9).all()
        assert (path[:, 1] >= LAT0 - 1e-9).all() and (path[:, 1] <= LAT0 + D + 1e-9).all()
        # every segment crosses no obstacle: its length is the geodesic's within 0.1 %
        _, _, seg = geod.inv(path[:-1, 0], path[:-1, 1], path[1:, 0], path[1:, 1])
        assert res.length == pytest.approx(float(np.sum(seg)), rel=1e-3)
        assert res.length == pytest.approx(float(np.sum(seg)), rel=10 * m.crs.distortion + 1e-9)
        straight += len(path) == 2
        checked += 1
    assert checked > 150 and straight > 20


def test_lonlat_paths_are_exact_in_the_planning_frame(lonlat):
    """Turns sit exactly on the topology's corners, and every segment lies in one of the cells
    it crosses (exact orientation tests in the local frame)."""
    from fractions import Fraction

    m, init = lonlat
    t = m.topology
    corners = {tuple(c) for c in t.corners.tolist()}
    rng = np.random.default_rng(4)
    goals = np.column_stack([LON0 + rng.uniform(0, D, 60), LAT0 + rng.uniform(0, D, 60)])
    rings = [t.corners[t.ring(j)].tolist() for j in range(len(t.ring_ptr) - 1)]
    holes = [r for j, r in enumerate(rings) if t.ring_is_hole[j]]

    def strictly_inside(p, ring) -> bool:  # exact crossing number on the floats
        x, y = Fraction(p[0]), Fraction(p[1])
        inside = False
        for (ax, ay), (bx, by) in zip(ring, ring[1:] + ring[:1], strict=True):
            ax, ay, bx, by = map(Fraction, (ax, ay, bx, by))
            on_line = (bx - ax) * (y - ay) == (by - ay) * (x - ax)
            if on_line and min(ax, bx) <= x <= max(ax, bx) and min(ay, by) <= y <= max(ay, by):
                return False  # on the wall: free
            if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
                inside = not inside
        return inside

    for res in init.get_goals(goals):
        if not res.reachable:
            continue
        local = res.local_path
        assert all(tuple(p) in corners for p in local[1:-1].tolist())
        for a, b in zip(local[:-1], local[1:], strict=True):
            mid = [(Fraction(u) + Fraction(v)) / 2 for u, v in zip(a, b, strict=True)]
            assert not any(strictly_inside(mid, h) for h in holes)


def test_geographic_crs_other_than_wgs84(tmp_path):
    from pyproj import Geod

    src = _write_map(tmp_path / "etrs.geojson", _ring(LON0, LAT0, LON0 + D, LAT0 + D), [])
    m = cdt_cli.build_map(src, crs="EPSG:4258")  # ETRS89 (GRS80 ellipsoid)
    a, b = (LON0 + 0.001, LAT0 + 0.001), (LON0 + 0.011, LAT0 + 0.01)
    res = m.set_init(a).get_goal(b)
    want = Geod(ellps="GRS80").inv(*a, *b)[2]
    assert res.length == pytest.approx(want, rel=1e-6)


@pytest.fixture(scope="module")
def utm_geojson(tmp_path_factory):
    d = tmp_path_factory.mktemp("utmgj")
    e, n = 500000.0, 4600000.0
    src = _write_map(
        d / "campus.geojson",
        _ring(e, n, e + 200, n + 150),
        [_ring(e + 80, n + 20, e + 120, n + 150)],
        "urn:ogc:def:crs:EPSG::32629",
    )
    assert run_cli("build-map", src, "-o", d / "c.cdtmap", "-q")[0] == 0
    code, _, err = run_cli(
        "set-init", d / "c.cdtmap", "--start", e + 10, n + 10, "-o", d / "c.cdtinit"
    )
    assert code == 0, err
    return d, cdt_cli.load_init(d / "c.cdtinit")


def test_utm_geotiff_has_the_epsg_code_and_exact_centres(utm_geojson):
    d, init = utm_geojson
    for name in ("f.tif", "f.npy", "f.png"):
        code, out, err = run_cli(
            "distance-field", d / "c.cdtinit", "-o", d / name, "--resolution", "0.5"
        )
        assert code == 0, err
    with tifffile.TiffFile(d / "f.tif") as tif:
        page = tif.pages[0]
        values = page.asarray()
        tags = {t.code: t.value for t in page.tags.values()}
    keys = tags[34735]
    entries = {keys[i]: keys[i + 3] for i in range(4, len(keys), 4)}
    assert entries[3072] == 32629 and entries[1024] == 1
    assert tags[42113] == "inf"
    npy = np.load(d / "f.npy")
    assert np.array_equal(values, npy) and values.shape == (300, 400)
    side = json.loads((d / "f.npy.json").read_text())
    assert side["crs"]["epsg"] == 32629 and side["step"] == [0.5, -0.5]
    png = cv2.imread(str(d / "f.png"))
    assert png.shape[1] == 2 * 400  # the same grid, each cell 2 x 2 pixels (600 px at least)
    sx, sy = tags[33550][:2]
    tx, ty = tags[33922][3:5]
    assert (tx, ty) == (500000.0, 4600150.0)
    rows, cols = np.indices(values.shape)[:, ::13, ::17].reshape(2, -1)
    field64 = init.distance_field(resolution=0.5, north_up=True, dtype=np.float64)
    _centres_equal_get_goal(init, field64, (tx, ty), (sx, -sy), rows, cols)
    assert np.array_equal(field64.astype(np.float32), values)
    # north up: row 0 is the northern edge, where the obstacle reaches the boundary
    assert not np.isfinite(values[0, 200]) and np.isfinite(values[-1, 200])


def test_lonlat_geotiff_names_its_local_projection(lonlat, tmp_path):
    m, init = lonlat
    m.save(tmp_path / "ll.cdtmap")
    init.save(tmp_path / "ll.cdtinit")
    code, _, err = run_cli("distance-field", tmp_path / "ll.cdtinit", "-o", tmp_path / "f.tif")
    assert code == 0, err
    with tifffile.TiffFile(tmp_path / "f.tif") as tif:
        tags = {t.code: t.value for t in tif.pages[0].tags.values()}
    keys = tags[34735]
    entries = {keys[i]: keys[i + 3] for i in range(4, len(keys), 4)}
    assert entries[2048] == 4326 and entries[3075] == 12 and entries[3072] == 32767
    ids = [keys[i] for i in range(4, len(keys), 4)]
    assert ids == sorted(ids)
    lon0, lat0 = tags[34736][2:4]
    assert lon0 == pytest.approx(LON0 + D / 2, abs=1e-6) and lat0 == pytest.approx(
        LAT0 + D / 2, abs=1e-6
    )


def test_render_puts_the_north_edge_at_the_top(utm_geojson, tmp_path):
    d, _ = utm_geojson
    for args in (("render", d / "c.cdtmap"), ("render", d / "c.cdtmap", "--init", d / "c.cdtinit")):
        code, _, err = run_cli(*args, "-o", tmp_path / "r.png", "--style", "plain")
        assert code == 0, err
        img = cv2.imread(str(tmp_path / "r.png")).astype(int)
        h, w = img.shape[:2]
        # the obstacle spans x 80..120 of 200 and y 20..150 of 150: dark at the top middle
        top, bottom = img[h // 20, w // 2], img[int(h * 0.95), w // 2]
        assert top.sum() < 300 and bottom.sum() > 300


def test_bad_crs_and_out_of_range_lonlat_are_one_line_errors(tmp_path):
    src = _write_map(tmp_path / "p.geojson", _ring(0, 0, 500, 400), [])
    for crs, words in (("EPSG:999999", "unknown CRS"), ("lonlat", "not longitudes")):
        code, _, err = run_cli("build-map", src, "--crs", crs, "-o", tmp_path / "p.cdtmap")
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "p.cdtmap").exists()
    for member in (5, {"type": "link", "properties": {"href": "x"}}, {"type": "name"}):
        doc = json.loads(src.read_text())
        doc["crs"] = member
        bad = tmp_path / "bad.geojson"
        bad.write_text(json.dumps(doc))
        code, _, err = run_cli("build-map", bad, "-o", tmp_path / "b.cdtmap")
        assert code == 2 and '"crs" member' in err and len(err.strip().splitlines()) == 1


def test_planar_files_stay_planar_and_z_is_noted(tmp_path):
    src = _write_map(tmp_path / "z.geojson", _ring(0, 0, 10, 10), [], z=True)
    code, out, err = run_cli("build-map", src, "-o", tmp_path / "z.cdtmap")
    assert code == 0 and "Z coordinates" in err and len(err.strip().splitlines()) == 1
    m = cdt_cli.load_map(tmp_path / "z.cdtmap")
    assert m.crs is None and m.units == "map units"
    assert m.set_init((1, 1)).get_goal((9, 9)).length == pytest.approx(8 * 2**0.5, rel=1e-15)


def test_messages_tell_millimetres_apart_at_utm(utm_geojson):
    d, _ = utm_geojson
    code, _, err = run_cli("get-goal", d / "c.cdtinit", "--goal", "500100.0014", "4600100.0021")
    assert code == 4 and "(500100.0014, 4600100.0021)" in err


def test_export_is_in_the_input_crs_and_reads_back(lonlat, tmp_path):
    import shapely.geometry as sg

    m, init = lonlat
    m.save(tmp_path / "ll.cdtmap")
    assert run_cli("export", tmp_path / "ll.cdtmap", "-o", tmp_path / "x.geojson")[0] == 0
    doc = json.loads((tmp_path / "x.geojson").read_text())
    assert doc["crs"]["properties"]["name"] == "urn:ogc:def:crs:OGC:1.3:CRS84"
    for f in doc["features"]:
        g = sg.shape(f["geometry"])
        assert g.is_valid
        x0, y0, x1, y1 = g.bounds
        assert LON0 - 1e-9 <= x0 <= x1 <= LON0 + D + 1e-9
        assert LAT0 - 1e-9 <= y0 <= y1 <= LAT0 + D + 1e-9
    back = cdt_cli.build_map(tmp_path / "x.geojson")
    assert back.crs.name == m.crs.name
    goal = (LON0 + 0.011, LAT0 + 0.011)
    a, b = init.get_goal(goal), back.set_init(init.start).get_goal(goal)
    assert b.length == pytest.approx(a.length, rel=1e-9)


def test_utm_export_names_its_epsg_code(utm_geojson, tmp_path):
    d, _ = utm_geojson
    assert run_cli("export", d / "c.cdtmap", "-o", tmp_path / "x.geojson")[0] == 0
    doc = json.loads((tmp_path / "x.geojson").read_text())
    assert doc["crs"]["properties"]["name"] == "urn:ogc:def:crs:EPSG::32629"
    assert doc["bbox"] == [500000.0, 4600000.0, 500200.0, 4600150.0]


def test_pixel_frame_inflate_says_its_metres(utm_ros, tmp_path):
    d, _ = utm_ros
    args = ("build-map", d / "u.yaml", "--frame", "pixel", "--inflate", "3")
    code, out, err = run_cli(*args, "-o", tmp_path / "p.cdtmap")
    assert code == 0 and f"{3 * 0.1:.12g} m" in err and "3 px" in out
    code, out, _ = run_cli(
        "build-map", d / "u.yaml", "--inflate", "0.3", "-o", tmp_path / "w.cdtmap"
    )
    assert code == 0 and "0.3 m" in out and "1 px" in out  # simplify stays in pixels
    code, out, _ = run_cli("build-map", "--help")
    assert "metres for a ROS map" in " ".join(out.split())


def _geotiff(path, band, *, tie=(0, 0, 0, 500000.0, 4600000.0, 0), res=0.5, epsg=32629, **kw):
    keys = (1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, kw.get("raster_type", 1), 3072, 0, 1, epsg)
    extratags = [
        (33550, "d", 3, (res, res, 0.0), False),
        (33922, "d", 6, tie, False),
        (34735, "H", len(keys), keys, False),
    ]
    if "nodata" in kw:
        extratags.append((42113, "s", 0, str(kw["nodata"]), False))
    tifffile.imwrite(path, band, extratags=extratags)
    return path


@pytest.mark.parametrize("kind", ["mask", "grey", "float"])
def test_geotiff_occupancy_is_placed_in_its_crs(tmp_path, kind):
    blocked = np.zeros((40, 60), bool)
    blocked[5:35, 30] = True
    band = {
        "mask": blocked.astype(np.uint8),
        "grey": np.where(blocked, 0, 254).astype(np.uint8),
        "float": blocked.astype(np.float32),
    }[kind]
    src = _geotiff(tmp_path / "occ.tif", band)
    m = cdt_cli.build_map(src, simplify=0)
    assert m.frame.name == "world" and m.crs.epsg == 32629 and m.units == "m"
    assert m.frame.origin == (500000.0, 4600000.0) and m.frame.scale == (0.5, -0.5)
    ref = cdt_cli.build_map(blocked, simplify=0)  # the same pixels in the pixel frame
    a, b = (5.0, 20.0), (55.0, 20.0)
    want = ref.set_init(a).get_goal(b).length * 0.5
    world = [tuple(m.frame.to_frame(np.array(p))) for p in (a, b)]
    got = m.set_init(world[0]).get_goal(world[1]).length
    assert got == pytest.approx(want, rel=1e-12)
    m.save(tmp_path / "m.cdtmap")
    m.set_init(world[0]).save(tmp_path / "m.cdtinit")
    assert run_cli("distance-field", tmp_path / "m.cdtinit", "-o", tmp_path / "f.tif")[0] == 0
    with tifffile.TiffFile(tmp_path / "f.tif") as tif:
        tags = {t.code: t.value for t in tif.pages[0].tags.values()}
    assert tags[33922][3:5] == (500000.0, 4600000.0) and tags[34735][-1] == 32629


def test_geotiff_pixel_is_point_nodata_and_refusals(tmp_path):
    band = np.zeros((20, 30), np.uint8)
    band[:, 15] = 1
    band[0:3, 0:3] = 9  # nodata: unknown, so blocked by default
    src = _geotiff(tmp_path / "p.tif", band, raster_type=2, nodata=9)
    m = cdt_cli.build_map(src, simplify=0)
    assert m.frame.origin == (500000.0 - 0.25, 4600000.0 + 0.25)
    assert m.describe_point(tuple(m.frame.to_frame(np.array([1.5, 1.5])))) is not None
    assert m.describe_point(tuple(m.frame.to_frame(np.array([5.5, 5.5])))) is None
    code, _, err = run_cli(
        "build-map", _geotiff(tmp_path / "g.tif", band, epsg=4326), "-o", tmp_path / "g.cdtmap"
    )
    assert code == 2 and "projected CRS" in err and len(err.strip().splitlines()) == 1


def test_plan_caches_a_lonlat_map(tmp_path):
    src = _write_map(
        tmp_path / "ll.geojson", _ring(LON0, LAT0, LON0 + D, LAT0 + D), LONLAT_OBSTACLES
    )
    args = ("plan", src, "--crs", "lonlat", "--start", LON0 + 0.001, LAT0 + 0.006)
    args += (
        "--goal",
        LON0 + 0.011,
        LAT0 + 0.006,
        "--cache-dir",
        tmp_path / "cache",
        "--format",
        "json",
    )
    first = run_cli(*args)
    again = run_cli(*args)
    assert first[0] == again[0] == 0 and first[1] == again[1]
    assert "not in the cache" not in again[2] and "from the cache" in again[2]
    length = json.loads(first[1])[0]["length"]
    assert 900 < length < 1300  # metres, not degrees


@settings(max_examples=15, deadline=None)
@given(
    lon=st.floats(-179.0, 178.0),
    lat=st.floats(-85.0, 84.0),
    side=st.sampled_from([0.001, 0.01, 0.1, 0.5]),
    t=st.lists(st.floats(0.02, 0.98), min_size=4, max_size=4),
)
def test_open_lonlat_maps_anywhere_give_geodesic_lengths(lon, lat, side, t):
    """A box without obstacles anywhere on the globe (not across the antimeridian or a pole):
    the straight answer's length is the WGS84 geodesic's within 0.1 % and within the map's
    recorded distortion."""
    from pyproj import Geod

    with tempfile.TemporaryDirectory() as d:  # hypothesis runs many examples per fixture
        src = _write_map(Path(d) / "box.geojson", _ring(lon, lat, lon + side, lat + side), [])
        m = cdt_cli.build_map(src, crs="lonlat")
    distortion = m.crs.distortion
    assert distortion < 1e-4
    a = (lon + t[0] * side, lat + t[1] * side)
    b = (lon + t[2] * side, lat + t[3] * side)
    res = m.set_init(a).get_goal(b)
    want = Geod(ellps="WGS84").inv(*a, *b)[2]
    assert res.reachable and len(res.path) == 2
    assert res.length == pytest.approx(want, rel=min(1e-3, distortion + 1e-9))
