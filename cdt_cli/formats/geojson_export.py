"""Export a topology as GeoJSON: free space, cells and cutlines, in the map's frame.

The ``"role": "free"`` features are exactly what the GeoJSON map reader accepts back as free
space, so an exported map can be rebuilt or inspected in any GIS tool. Plain json only.
"""

from __future__ import annotations

import numpy as np

from cdt_cli.frame import Frame
from cdt_cli.topology import Topology


def _closed(points: list[list[float]], ids: list[int], flip: bool) -> list[list[float]]:
    """A GeoJSON linear ring through ``points[ids]`` (reversed when the frame mirrors, so that
    shells stay counter-clockwise): the first position repeated at the end."""
    ring = [points[i] for i in (ids[::-1] if flip else ids)]
    return ring + [ring[0]]


def _inside(point: np.ndarray, ring: np.ndarray) -> bool:
    """Even-odd point-in-polygon test (only used to sort holes between outer rings)."""
    x, y = point
    x0, y0 = ring[:, 0], ring[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return bool(np.count_nonzero(crosses & (x < x_at)) % 2)


def _component_geometry(
    t: Topology, points: list[list[float]], rings: list[int], flip: bool
) -> dict:
    """Polygon for one outer ring with its holes; MultiPolygon if a component has several."""
    outers = [j for j in rings if not t.ring_is_hole[j]]
    holes = [j for j in rings if t.ring_is_hole[j]] if outers else []
    polygons = [[_closed(points, t.ring(j).tolist(), flip)] for j in outers]
    for h in holes:
        owner = 0
        if len(outers) > 1:
            probe = t.corners[t.ring(h)[0]]
            inside = (i for i, j in enumerate(outers) if _inside(probe, t.corners[t.ring(j)]))
            owner = next(inside, 0)
        polygons[owner].append(_closed(points, t.ring(h).tolist(), flip))
    if len(polygons) == 1:
        return {"type": "Polygon", "coordinates": polygons[0]}
    return {"type": "MultiPolygon", "coordinates": polygons}


def _feature(geometry: dict, properties: dict) -> dict:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def topology_to_geojson(topology: Topology, frame: Frame | None = None) -> dict:
    """A FeatureCollection with ``free`` (per component), ``cell`` and ``cutline`` features, in
    the map's frame: ``frame`` maps the topology's local coordinates to it (None: as stored)."""
    t = topology
    xy = t.corners if frame is None else frame.to_frame(t.corners)
    flip = frame is not None and frame.scale[0] * frame.scale[1] < 0
    box = np.asarray(t.bounds, np.float64).reshape(2, 2)
    box = box if frame is None else frame.to_frame(box)
    points = xy.tolist()
    features = []
    for k in range(t.n_components):
        rings = np.flatnonzero(t.ring_component == k).tolist()
        if rings:
            geometry = _component_geometry(t, points, rings, flip)
            props = {"role": "free", "component": k, "holes": int(t.component_holes[k])}
            features.append(_feature(geometry, props))
    ptr, cell_corners = t.cell_ptr.tolist(), t.cell_corners.tolist()
    for i in range(t.n_cells):
        ring = _closed(points, cell_corners[ptr[i] : ptr[i + 1]], flip)
        geometry = {"type": "Polygon", "coordinates": [ring]}
        props = {"role": "cell", "cell": i, "component": int(t.cell_component[i])}
        features.append(_feature(geometry, props))
    ends = xy[t.cutlines].tolist()
    cells = t.cutline_cells.tolist()
    for e in range(t.n_cutlines):
        geometry = {"type": "LineString", "coordinates": ends[e]}
        features.append(_feature(geometry, {"role": "cutline", "cutline": e, "cells": cells[e]}))
    return {
        "type": "FeatureCollection",
        "bbox": [*box.min(axis=0).tolist(), *box.max(axis=0).tolist()],
        "features": features,
    }
