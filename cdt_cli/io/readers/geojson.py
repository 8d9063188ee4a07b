"""GeoJSON maps: a boundary polygon minus obstacles, or the union of "free" polygons.

Free space is returned as valid shapely polygons. Validity is what keeps obstacles that meet
at a single point closed there: shapely represents such a pinch as holes (or a hole and the
shell) touching at one point, which the polygon builder downstream turns into two corners
with equal coordinates that no path passes between.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.polygon import orient

from cdt_cli.errors import MAX_MAGNITUDE, CdtError, shown
from cdt_cli.geometry.frame import Frame
from cdt_cli.io.readers.source import Source


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise CdtError(f"number {text} is out of range")
    return v


def _no_constant(name: str) -> float:
    raise CdtError(f"{name} is not a valid coordinate")


def _ring(coords: Any, what: str) -> np.ndarray:
    """(n, 2) float64 positions of one ring (extra dimensions such as altitude dropped)."""
    if not isinstance(coords, list) or not all(isinstance(p, list) and len(p) >= 2 for p in coords):
        raise CdtError(f"{what}: a ring must be a list of [x, y] positions")
    flat = [v for p in coords for v in p[:2]]
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in flat):
        raise CdtError(f"{what}: coordinates must be numbers")
    try:
        xy = np.array(flat, dtype=np.float64).reshape(-1, 2)
    except OverflowError:
        raise CdtError(f"{what}: a coordinate is out of range") from None
    if not np.isfinite(xy).all() or np.abs(xy).max() > MAX_MAGNITUDE:
        raise CdtError(f"{what}: a coordinate is out of range (|x| <= {MAX_MAGNITUDE:g})")
    if np.any(xy[1:] != xy[:-1], axis=1).sum() < 2:  # fewer than 3 points once repeats go
        raise CdtError(f"{what}: a ring needs at least 3 distinct points")
    return xy


def _polygon(rings: Any, what: str) -> shapely.Geometry:
    """The area of a Polygon: its shell (made valid) minus its holes (made valid). Every hole
    must lie inside the shell (RFC 7946 3.1.6): one outside or around it would otherwise turn
    into free space nobody declared. Subtracting, rather than making the ring set valid as a
    whole, keeps a hole that touches the shell along an edge an obstacle (GEOS's make_valid
    turns such a hole into a line and drops it)."""
    if not isinstance(rings, list) or not rings:
        raise CdtError(f"{what}: a Polygon needs at least one ring")
    area = _polygonal(shapely.make_valid(Polygon(_ring(rings[0], what))))
    holes = []
    for k, ring in enumerate(rings[1:], 1):
        hole = _polygonal(shapely.make_valid(Polygon(_ring(ring, what))))
        if not area.covers(hole):
            raise CdtError(f"{what}: hole {k} (ring {k + 1}) is not inside its shell")
        holes.append(hole)
    return area.difference(shapely.union_all(holes)) if holes else area


def _geometry(geom: Any, what: str, types: tuple[str, ...]) -> shapely.Geometry:
    """A valid polygonal shapely geometry from a GeoJSON geometry object (the parts of a
    MultiPolygon are united)."""
    if not isinstance(geom, dict) or geom.get("type") not in types:
        got = geom.get("type") if isinstance(geom, dict) else type(geom).__name__
        raise CdtError(f"{what} must be a {' or '.join(types)}, got {got}")
    coords = geom.get("coordinates")
    if geom["type"] == "Polygon":
        return _polygonal(_polygon(coords, what))
    if not isinstance(coords, list):
        raise CdtError(f"{what}: MultiPolygon coordinates must be a list of polygons")
    return _polygonal(shapely.union_all([_polygon(c, what) for c in coords]))


def _polygonal(geom: shapely.Geometry) -> shapely.Geometry:
    """Only the areal parts: making valid or subtracting can leave stray lines and points."""
    parts = [p for p in shapely.get_parts(geom) if isinstance(p, (Polygon, MultiPolygon))]
    return shapely.union_all(parts) if parts else Polygon()


def _minus(space: shapely.Geometry, obstacles: shapely.Geometry) -> shapely.Geometry:
    """The boundary's area minus the obstacles. Obstacles strictly inside it and without holes
    of their own (the usual map) simply become its holes; GEOS's overlay would node every edge
    against the others, which takes seconds on an obstacle with thousands of thin spikes."""
    parts = shapely.get_parts(obstacles)
    if (
        isinstance(space, Polygon)
        and not shapely.get_num_interior_rings(parts).any()
        and shapely.contains_properly(space, obstacles)
    ):
        return Polygon(space.exterior, [*space.interiors, *(p.exterior for p in parts)])
    return space.difference(obstacles)


def _as_multipolygon(geom: shapely.Geometry) -> MultiPolygon:
    """Counter-clockwise shells and clockwise holes, no empty parts.

    Overlay results of valid inputs are valid (GEOS guarantees it), so validity is not
    re-checked: on a large map that check costs more than the overlay.
    """
    polys = [orient(p, 1.0) for p in shapely.get_parts(_polygonal(geom)) if p.area > 0]
    return MultiPolygon(polys)


#: The roles a polygon feature may have (design.md, "GeoJSON maps"). A polygon with another
#: role, or none, is refused: dropping it silently would let paths through an obstacle.
ROLES = ("boundary", "obstacle", "free")
#: Polygon roles that ``cdt export`` writes beside the free space and the reader skips.
IGNORED_ROLES = ("cell",)
_POLYGONAL = ("Polygon", "MultiPolygon")


def free_space_of(doc: Any) -> MultiPolygon:
    """Free space of a parsed GeoJSON document (see the module docstring)."""
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise CdtError("not a GeoJSON FeatureCollection")
    features = doc.get("features")
    if not isinstance(features, list):
        raise CdtError("'features' must be a list")
    by_role: dict[str, list] = {role: [] for role in ROLES}
    for i, f in enumerate(features):
        if not isinstance(f, dict):
            raise CdtError(f"feature {i} is not an object")
        props = f.get("properties") or {}
        role = props.get("role") if isinstance(props, dict) else None
        geometry = f.get("geometry")
        polygonal = isinstance(geometry, dict) and geometry.get("type") in _POLYGONAL
        if isinstance(role, str) and role in by_role:
            by_role[role].append((i, geometry))
        elif polygonal and not (isinstance(role, str) and role in IGNORED_ROLES):
            raise CdtError(
                f"feature {i}: a {geometry['type']} needs a role, one of "
                f"{', '.join(map(repr, ROLES))}; got {shown(repr(role), 60)}"
            )
    boundary, obstacles, free = by_role["boundary"], by_role["obstacle"], by_role["free"]
    if len(boundary) > 1:
        raise CdtError(f"{len(boundary)} features have role 'boundary'; expected one")
    if boundary and free:
        raise CdtError("has both a 'boundary' and 'free' features; expected one or the other")
    if boundary:
        i, g = boundary[0]
        space = _geometry(g, f"boundary (feature {i})", ("Polygon",))
        if space.is_empty:
            raise CdtError(f"boundary (feature {i}) encloses no area")
        blocked = [
            _geometry(g, f"obstacle (feature {j})", ("Polygon", "MultiPolygon"))
            for j, g in obstacles
        ]
        if blocked:
            space = _minus(space, shapely.union_all(blocked))
    elif free:
        space = shapely.union_all(
            [_geometry(g, f"free (feature {j})", ("Polygon", "MultiPolygon")) for j, g in free]
        )
    else:
        raise CdtError("no feature with role 'boundary' (or 'free')")
    result = _as_multipolygon(space)
    if result.is_empty:
        raise CdtError("no free space (the obstacles cover the boundary)")
    return result


def _has_z(doc: Any) -> bool:
    """Whether the first position of some feature carries a third (altitude) coordinate."""
    for f in doc.get("features") or ():
        geometry = f.get("geometry") if isinstance(f, dict) else None
        coords = geometry.get("coordinates") if isinstance(geometry, dict) else None
        while isinstance(coords, list) and coords and isinstance(coords[0], list):
            coords = coords[0]
        if isinstance(coords, list) and len(coords) > 2:
            return True
    return False


def read_geojson(path: Path, data: bytes, *, frame: str | None, crs: str | None = None) -> Source:
    if frame not in (None, "geojson"):
        raise CdtError(f"frame {frame!r} is not available: a GeoJSON map uses its own coordinates")
    try:
        doc = json.loads(data, parse_float=_finite_float, parse_constant=_no_constant)
    except json.JSONDecodeError as e:
        raise CdtError(f"not valid JSON (line {e.lineno}, column {e.colno}: {e.msg})") from None
    except (UnicodeDecodeError, ValueError) as e:
        raise CdtError(f"not valid JSON ({e})") from None
    except RecursionError:
        raise CdtError("not a GeoJSON map (nested too deeply)") from None
    from cdt_cli.io.crs import lonlat_hint, planned_free_space

    given = free_space_of(doc)
    free, map_crs = planned_free_space(given, doc, crs)
    fr = Frame.identity("geojson")
    params = {"frame": fr.name}
    if map_crs is not None:  # the option as given (the plan cache compares it), else the file's
        params["crs"] = crs if crs is not None else map_crs["name"]
    hint = lonlat_hint(tuple(given.bounds)) if map_crs is None and crs is None else None
    notes = (
        *(("Z coordinates (altitudes) dropped: cdt plans in 2D",) if _has_z(doc) else ()),
        *((hint,) if hint else ()),
    )
    return Source(
        occupied=None,
        free_space=free,
        frame=fr,
        sha256=hashlib.sha256(data).hexdigest(),
        params=params,
        path=str(path),
        kind="geojson",
        crs=map_crs,
        notes=notes,
    )
