"""Export a topology as GeoJSON: free space, cells and cutlines, in the map's frame.

The ``"role": "free"`` features are exactly what the GeoJSON map reader accepts back as free
space, so an exported map can be rebuilt or inspected in any GIS tool. Plain json only.
"""

from __future__ import annotations

import numpy as np

from cdt_cli.geometry.frame import Frame
from cdt_cli.mesh.topology import Topology


def _closed(ring: list[list[float]], ccw: bool) -> list[list[float]]:
    """A GeoJSON linear ring (the first position repeated at the end), counter-clockwise for
    a shell and clockwise for a hole, as RFC 7946 asks."""
    if (_area(ring) > 0) != ccw:
        ring = ring[::-1]
    return ring + [ring[0]]


def _area(ring: list[list[float]]) -> float:
    """Signed area (shoelace): positive when counter-clockwise."""
    a = np.asarray(ring, np.float64)
    x, y = a[:, 0], a[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _loops(ring: list[list[float]]) -> list[list[list[float]]]:
    """A ring split at every point it passes twice into loops that are simple there.

    A free-space ring may touch itself at a pinch (two obstacles meeting at a corner). OGC
    (and GEOS's is_valid) forbid a self-touching ring, but accept the same region as a shell
    with a hole touching it, or as two polygons meeting at a point, which is what these loops
    become. Loops of no area (a spike out and back) are dropped.
    """
    stack: list[list[float]] = []
    seen: dict[tuple[float, float], int] = {}
    loops = []
    for p in ring:
        key = (p[0], p[1])
        i = seen.get(key)
        if i is None:
            seen[key] = len(stack)
            stack.append(p)
            continue
        loops.append(stack[i:])
        for q in stack[i + 1 :]:
            del seen[(q[0], q[1])]
        del stack[i + 1 :]
    loops.append(stack)
    return [loop for loop in loops if len(loop) >= 3 and _area(loop) != 0]


def _inside(point: list[float], ring: np.ndarray) -> bool:
    """Even-odd point-in-polygon test (only used to sort holes between outer rings)."""
    x, y = point
    x0, y0 = ring[:, 0], ring[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return bool(np.count_nonzero(crosses & (x < x_at)) % 2)


def _component_geometry(t: Topology, points: list[list[float]], rings: list[int]) -> dict:
    """Polygon for one outer ring with its holes; MultiPolygon if a component has several
    (also when a ring pinched at a point splits into lobes)."""
    shells, holes = [], []
    for j in rings:
        ring = [points[i] for i in t.ring(j).tolist()]
        whole = _area(ring) > 0
        for loop in _loops(ring):
            # a loop turning as its ring is what the ring is; one turning back is the other
            same = (_area(loop) > 0) == whole
            (holes if same == bool(t.ring_is_hole[j]) else shells).append(loop)
    if not shells:
        return {"type": "Polygon", "coordinates": []}
    polygons = [[_closed(shell, True)] for shell in shells]
    arrays = [np.asarray(shell, np.float64) for shell in shells]
    for hole in holes:
        owner = 0
        if len(shells) > 1:  # the shell holding most of its points (it may touch at one)
            owner = max(range(len(shells)), key=lambda k: sum(_inside(p, arrays[k]) for p in hole))
        polygons[owner].append(_closed(hole, False))
    if len(polygons) == 1:
        return {"type": "Polygon", "coordinates": polygons[0]}
    return {"type": "MultiPolygon", "coordinates": polygons}


def _feature(geometry: dict, properties: dict) -> dict:
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def topology_to_geojson(topology: Topology, frame: Frame | None = None, crs=None) -> dict:
    """A FeatureCollection with ``free`` (per component), ``cell`` and ``cutline`` features, in
    the map's frame: ``frame`` maps the topology's local coordinates to it (None: as stored);
    ``crs`` (the map's ``MapCrs``) takes them back to lon/lat for a geographic CRS and names
    the CRS in a ``crs`` member."""
    t = topology
    xy = t.corners if frame is None else frame.to_frame(t.corners)
    box = np.asarray(t.bounds, np.float64).reshape(2, 2)
    box = box if frame is None else frame.to_frame(box)
    if crs is not None and crs.geographic:
        xy = crs.inverse(xy)
        box = np.array([xy.min(axis=0), xy.max(axis=0)])
    points = xy.tolist()
    features = []
    for k in range(t.n_components):
        rings = np.flatnonzero(t.ring_component == k).tolist()
        if rings:
            geometry = _component_geometry(t, points, rings)
            props = {"role": "free", "component": k, "holes": int(t.component_holes[k])}
            features.append(_feature(geometry, props))
    ptr, cell_corners = t.cell_ptr.tolist(), t.cell_corners.tolist()
    for i in range(t.n_cells):
        ring = _closed([points[c] for c in cell_corners[ptr[i] : ptr[i + 1]]], True)
        geometry = {"type": "Polygon", "coordinates": [ring]}
        props = {"role": "cell", "cell": i, "component": int(t.cell_component[i])}
        features.append(_feature(geometry, props))
    ends = xy[t.cutlines].tolist()
    cells = t.cutline_cells.tolist()
    for e in range(t.n_cutlines):
        geometry = {"type": "LineString", "coordinates": ends[e]}
        features.append(_feature(geometry, {"role": "cutline", "cutline": e, "cells": cells[e]}))
    doc = {
        "type": "FeatureCollection",
        "bbox": [*box.min(axis=0).tolist(), *box.max(axis=0).tolist()],
        "features": features,
    }
    member = None if crs is None else crs.member()
    return doc if member is None else {"type": doc["type"], "crs": member, **doc}
