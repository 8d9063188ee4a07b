"""Coordinate reference systems of vector maps, with pyproj (PROJ).

A GeoJSON map's coordinates are in a CRS named by ``--crs`` (API ``crs=``), else by the
file's legacy ``crs`` member, else they are plane coordinates ("planar": lengths in the file's
units, as cdt has always read them). A *projected* CRS (UTM, a national grid) is planned in its
own coordinates and only recorded, so fields and exports can name it. A *geographic* CRS
(WGS84 lon/lat as RFC 7946 defines it, ETRS89, NAD83, ...) is planned in metres in a local
azimuthal equidistant projection on the CRS's own ellipsoid, centred on the map: every vertex,
start and goal is projected once (PROJ, nanometre accuracy), planned exactly there, and paths
come back in the CRS once. Its scale error over the map (``distortion``) bounds how far a
length in the projection is from the same length on the ellipsoid.

pyproj is imported here only, and only for a map that has a CRS: loading a planar or raster
map and answering queries never imports it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdt_cli.errors import CdtError, shown

#: ``--crs planar``: the coordinates are plane coordinates, whatever the file says.
PLANAR = "planar"
#: RFC 7946's CRS (WGS84, longitude first), what ``--crs lonlat`` names.
LONLAT = "OGC:CRS84"


@dataclass(frozen=True)
class MapCrs:
    """The CRS of a map's coordinates and, when it is geographic, the projection planned in."""

    name: str  # as PROJ identifies it ("EPSG:32629", "OGC:CRS84", ...) or its WKT
    epsg: int | None  # its EPSG code, when it has one (GeoTIFF keys, export's ``crs`` member)
    unit: str  # the planning frame's unit: "m", or the projected CRS's own ("US survey foot")
    planning: str | None = None  # WKT of the local projection (geographic CRS only)
    distortion: float = 0.0  # largest |scale - 1| of ``planning`` over the map's extent
    _transformers: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def geographic(self) -> bool:
        return self.planning is not None

    def forward(self, xy: np.ndarray) -> np.ndarray:
        """Points (..., 2) in the CRS (x = longitude for a geographic one) -> planning frame."""
        return self._apply("forward", xy)

    def inverse(self, xy: np.ndarray) -> np.ndarray:
        """Planning-frame points (..., 2) -> the CRS."""
        return self._apply("inverse", xy)

    def _apply(self, way: str, xy: np.ndarray) -> np.ndarray:
        """``forward`` or ``inverse``; a point PROJ cannot convert (a latitude past a pole, a
        longitude of 1e300) comes back inf, which is outside every map, as for plane maps."""
        xy = np.asarray(xy, np.float64)
        if self.planning is None:
            return xy
        t = self._transformers.get(way)
        if t is None:
            from pyproj import CRS, Transformer

            src, dst = CRS.from_user_input(self.name), CRS.from_wkt(self.planning)
            if way == "inverse":
                src, dst = dst, src
            t = self._transformers[way] = Transformer.from_crs(src, dst, always_xy=True)
        x, y = t.transform(xy[..., 0], xy[..., 1])
        return np.stack([np.asarray(x, np.float64), np.asarray(y, np.float64)], axis=-1)

    def to_dict(self) -> dict[str, Any]:
        d = {"name": self.name, "epsg": self.epsg, "unit": self.unit}
        if self.planning is not None:
            d |= {"planning": self.planning, "distortion": self.distortion}
        return d

    @classmethod
    def from_dict(cls, d: Any) -> MapCrs:
        """Inverse of ``to_dict`` (from a map file: checked)."""
        if not isinstance(d, dict) or not isinstance(d.get("name"), str):
            raise CdtError("crs must be a mapping with a name")
        epsg, planning = d.get("epsg"), d.get("planning")
        if not (epsg is None or (isinstance(epsg, int) and not isinstance(epsg, bool))):
            raise CdtError(f"crs epsg must be an integer, got {epsg!r}")
        if not (planning is None or isinstance(planning, str)):
            raise CdtError("crs planning must be a WKT string")
        distortion = d.get("distortion", 0.0)
        if not isinstance(distortion, (int, float)) or isinstance(distortion, bool):
            raise CdtError("crs distortion must be a number")
        return cls(d["name"], epsg, str(d.get("unit", "m")), planning, float(distortion))

    def member(self) -> dict | None:
        """The legacy GeoJSON ``crs`` member naming this CRS (None when it has no authority
        code), so that an exported file reads back in the same CRS."""
        auth, _, code = self.name.partition(":")
        if not code or not auth.isalpha():
            return None
        urn = (
            "urn:ogc:def:crs:OGC:1.3:CRS84"
            if self.name == LONLAT
            else f"urn:ogc:def:crs:{auth}::{code}"
        )
        return {"type": "name", "properties": {"name": urn}}

    def describe(self) -> str:
        """One line for the build summary."""
        if self.planning is None:
            return f"{self.name} (planned in its own coordinates, {self.unit})"
        return (
            f"{self.name}, planned in metres in a local azimuthal equidistant projection "
            f"(scale error <= {self.distortion:.1e} over the map)"
        )


def member_crs_name(doc: Any) -> str | None:
    """The CRS a GeoJSON document names in its legacy (2008) ``crs`` member, if any."""
    if not isinstance(doc, dict) or doc.get("crs") is None:
        return None
    member = doc["crs"]
    props = member.get("properties") if isinstance(member, dict) else None
    name = props.get("name") if isinstance(props, dict) else None
    if not isinstance(member, dict) or member.get("type") != "name" or not isinstance(name, str):
        raise CdtError(
            'the "crs" member must be {"type": "name", "properties": {"name": ...}} '
            f"(linked CRSs are not read), got {shown(json.dumps(member), 80)}"
        )
    return name


def resolve_crs(name: str, bounds: tuple[float, float, float, float]) -> MapCrs | None:
    """The MapCrs of a CRS name (``EPSG:32629``, ``urn:ogc:def:crs:EPSG::4326``, ``lonlat``,
    ...) for a map whose coordinates span ``bounds`` (a geographic CRS's local projection is
    centred on them); None for ``planar``."""
    if name == PLANAR:
        return None
    crs = _parsed(name)
    if crs.is_projected:
        return _projected_crs(crs)
    if not crs.is_geographic:
        raise CdtError(f"CRS {shown(name, 80)!r} is neither geographic nor projected")
    xmin, ymin, xmax, ymax = bounds
    if not (-180 <= xmin <= xmax <= 180 and -90 <= ymin <= ymax <= 90):
        raise CdtError(
            f"coordinates x in [{xmin:.12g}, {xmax:.12g}], y in [{ymin:.12g}, {ymax:.12g}] "
            f"are not longitudes and latitudes (CRS {shown(name, 80)}; --crs planar for plane "
            "coordinates)"
        )
    lon0, lat0 = round((xmin + xmax) / 2, 6), round((ymin + ymax) / 2, 6)
    planning = _local_projection(crs, lon0, lat0)
    return MapCrs(_ident(crs), crs.to_epsg(), "m", planning.to_wkt(), _distortion(planning, bounds))


def projected_crs(name: str) -> MapCrs:
    """The MapCrs of a projected CRS (a georeferenced raster's); a geographic one is refused,
    its pixels are not square on the ground."""
    crs = _parsed(name)
    if not crs.is_projected:
        raise CdtError(
            f"{shown(name, 80)} is not a projected CRS: a raster in degrees has no square "
            "pixels on the ground (reproject it, e.g. gdalwarp -t_srs EPSG:...)"
        )
    return _projected_crs(crs)


def _parsed(name: str):
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_user_input(LONLAT if name == "lonlat" else name)
    except CRSError:
        raise CdtError(f"unknown CRS {shown(name, 80)!r} (PROJ does not know it)") from None


def _ident(crs) -> str:
    return crs.to_string() if crs.to_authority() else crs.to_wkt()


def _projected_crs(crs) -> MapCrs:
    return MapCrs(_ident(crs), crs.to_epsg(), _unit(crs))


def _unit(crs) -> str:
    units = {a.unit_name for a in crs.axis_info}
    unit = units.pop() if len(units) == 1 else "map units"
    return "m" if unit == "metre" else unit


def _local_projection(crs, lon0: float, lat0: float):
    """Azimuthal equidistant at (lon0, lat0) on the geographic CRS's datum: lengths along
    rays from the centre are exact, across them the scale grows as (rho / R)^2 / 6."""
    from pyproj.crs import ProjectedCRS
    from pyproj.crs.coordinate_operation import AzimuthalEquidistantConversion

    conversion = AzimuthalEquidistantConversion(lat0, lon0)
    return ProjectedCRS(conversion, name=f"cdt local AEQD {lat0} {lon0}", geodetic_crs=crs)


def _distortion(planning, bounds) -> float:
    """Largest |scale - 1| of either principal scale (Tissot's semi-axes) at the corners and
    edge midpoints of the map's box: for this projection the scale error grows with the
    distance from the centre, largest at the box's corners, so this bounds it over the map."""
    from pyproj import Proj

    xmin, ymin, xmax, ymax = bounds
    xs = np.array([xmin, xmax, xmin, xmax, (xmin + xmax) / 2, (xmin + xmax) / 2, xmin, xmax])
    ys = np.array([ymin, ymin, ymax, ymax, ymin, ymax, (ymin + ymax) / 2, (ymin + ymax) / 2])
    f = Proj(planning).get_factors(xs, ys)
    scales = np.concatenate([f.tissot_semimajor, f.tissot_semiminor])  # principal scales
    return float(np.max(np.abs(scales - 1.0)))


def planned_free_space(free, doc: Any, option: str | None):
    """A GeoJSON map's free space in its planning frame and its CRS (``MapCrs.to_dict()``, or
    None for plane coordinates): projected once when the CRS is geographic."""
    name = option if option is not None else member_crs_name(doc)
    if name is None:
        return free, None
    map_crs = resolve_crs(name, tuple(float(v) for v in free.bounds))
    if map_crs is None:
        return free, None
    if map_crs.geographic:
        free = _projected(free, map_crs)
    return free, map_crs.to_dict()


def lonlat_hint(bounds: tuple[float, float, float, float]) -> str | None:
    """A note for a file without a CRS whose coordinates look like lon/lat (within range,
    away from 0, spanning at most a degree): it is read as plane coordinates all the same."""
    xmin, ymin, xmax, ymax = bounds
    fits = -180 <= xmin <= xmax <= 180 and -90 <= ymin <= ymax <= 90
    if fits and max(xmax - xmin, ymax - ymin) <= 1 and max(map(abs, bounds)) >= 1:
        return (
            "no CRS named: read as plane coordinates; if they are WGS84 lon/lat (RFC 7946), "
            "pass --crs lonlat to plan in metres"
        )
    return None


def _projected(free, map_crs: MapCrs):
    """The free space with every vertex projected (rings stay rings; a ring that projection
    made invalid, possible only on a map spanning a good part of the globe, is refused)."""
    import shapely

    out = shapely.transform(free, map_crs.forward)
    if not shapely.is_valid(out):
        raise CdtError(
            "the map is too large for one local projection (its polygons are not valid once "
            "projected): pass a projected CRS with --crs"
        )
    return out


def map_crs(d: dict | None) -> MapCrs | None:
    """The MapCrs a map's metadata records (None: plane coordinates), one object per CRS so
    that its PROJ transformers are built once."""
    if d is None:
        return None
    key = json.dumps(d, sort_keys=True)
    if key not in _LOADED:
        _LOADED[key] = MapCrs.from_dict(d)
    return _LOADED[key]


_LOADED: dict[str, MapCrs] = {}
