"""Peer planners run on cdt's own conservative free space, and the raster they share.

Every peer must see the same free space as cdt: the union of the convex cells of
``m.topology`` (cdt's conservative polygons). ``free_raster`` turns those cells into a boolean
grid with ``k`` sub-cells per map unit that is free only where the cells are.
"""

from __future__ import annotations

import cv2
import numpy as np

SHIFT = 8  # fixed-point bits for cv2's sub-pixel polygon fill


def free_raster(topology, k: int, erode: bool = True) -> np.ndarray:
    """Boolean grid, ``grid[r, c]`` covers ``[c/k, (c+1)/k] x [r/k, (r+1)/k]`` of the map.

    Cells are filled one by one (they are convex and interior-disjoint, so islands and holes
    need no fill rule). cv2 also marks sub-cells the polygon edge merely crosses, so with
    ``erode`` one ring of sub-cells is removed: every remaining free sub-cell lies inside the
    polygons (conservative, as cdt's own geometry). Without it, the grid is a pixel-centre
    sampling, which is what a grid method such as FMM expects.
    """
    xmin, ymin, xmax, ymax = topology.bounds
    h, w = int(np.ceil((ymax - ymin) * k)), int(np.ceil((xmax - xmin) * k))
    grid = np.zeros((h, w), np.uint8)
    scale = k * (1 << SHIFT)
    origin = np.array([xmin, ymin])
    # pixel-centre sampling: cv2 treats integer coordinates as sub-cell centres
    offset = 0.0 if erode else -0.5 / k
    for i in range(topology.n_cells):
        poly = topology.cell_polygon(i)
        pts = np.round((poly - origin + offset) * scale).astype(np.int32)
        cv2.fillConvexPoly(grid, pts, 1, lineType=cv2.LINE_8, shift=SHIFT)
    if erode:
        grid = cv2.erode(grid, np.ones((3, 3), np.uint8), borderValue=0)
    return grid.astype(bool)
