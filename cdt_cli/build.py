"""build-map as a library call: source -> conservative polygons -> convex dissection.

Geometry libraries are imported here and only here (plus the modules this calls), so that
loading a saved map and answering queries stays light.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .dissection import DEFAULT_METHOD, dissect
from .errors import CdtError, finite_nonnegative
from .input import Source
from .polygons import free_space_from_geometry, free_space_from_mask
from .topology import Topology


def build_topology(
    source: Source,
    *,
    simplify: float | None = None,
    inflate: float = 0.0,
    method: str = DEFAULT_METHOD,
    progress: Callable[[str], None] | None = None,
) -> tuple[Topology, dict[str, float]]:
    """The convex-dissection topology of a map, in the map's frame, and seconds per stage.

    ``simplify`` is in pixels for rasters (default 1) and in the map's units for GeoJSON
    (default 0: planned exactly as given); ``inflate`` (robot radius) is in the map's units.
    """
    import shapely

    inflate = finite_nonnegative(inflate, "--inflate")
    if simplify is not None:
        simplify = finite_nonnegative(simplify, "--simplify")
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    frame = source.frame
    if source.occupied is not None:
        polys = free_space_from_mask(
            source.occupied,
            simplify=1.0 if simplify is None else simplify,
            inflate=frame.length_to_pixels(inflate),
            progress=progress,
        )
        if frame.name != "pixel" or frame.origin != (0.0, 0.0) or frame.scale != (1.0, 1.0):
            polys = list(shapely.transform(np.asarray(polys, dtype=object), frame.to_frame))
        h, w = source.occupied.shape
        box = frame.to_frame(np.array([[0.0, 0.0], [w, h]], dtype=np.float64))
        bounds = (*box.min(axis=0).tolist(), *box.max(axis=0).tolist())
    else:
        polys = free_space_from_geometry(
            source.free_space, simplify=simplify or 0.0, inflate=inflate
        )
        bounds = tuple(float(v) for v in source.free_space.bounds)
    times["polygons"] = time.perf_counter() - t0
    if not polys:
        what = "after inflation by the robot radius" if inflate > 0 else "in the map"
        raise CdtError(f"no free space left {what}")
    if progress is not None and sum(len(p.exterior.coords) for p in polys) > 20000:
        progress("convex dissection")
    t1 = time.perf_counter()
    topo = dissect(polys, bounds, method=method)
    times["dissection"] = time.perf_counter() - t1
    return topo, times


def summary(topo: Topology) -> dict[str, int]:
    """The counts build-map reports (the companion paper's Table I, and more)."""
    return {
        "components": topo.n_components,
        "holes": int(topo.component_holes.sum()),
        "vertices": len(topo.corners),
        "reflex_vertices": int(topo.corner_reflex.sum()),
        "cells": topo.n_cells,
        "cutlines": topo.n_cutlines,
    }
