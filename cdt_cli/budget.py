"""The memory budget of a build: bytes per pixel and per vertex, and the vertex limit.

A build's peak memory is bounded by the input: about 3.5 bytes a raster pixel (reading,
occupancy, tracing; docs/robustness.md) plus BYTES_PER_VERTEX a free-space vertex (the
polygons, the dissection, point location and the saved map), both measured. The number of
vertices is known only once the boundaries are traced and simplified (rasters) or the GeoJSON
is read, so that is where a map over ``max_vertices`` is refused, before the dissection
allocates by vertices.
Only the standard library here: the command line imports this to declare its options.
"""

from __future__ import annotations

import operator

from cdt_cli.errors import CdtError

#: Peak bytes per free-space vertex of build-map, the most measured (GeoJSON, where GEOS reads
#: the input; about 1 kB on rasters), rounded up.
BYTES_PER_VERTEX = 2500
#: Default --max-vertices: at most about 6 GB (2.5 GB on a raster); a 30 % speckle scan of
#: 2000 x 2000 pixels (2.3 million vertices) fits.
DEFAULT_MAX_VERTICES = 2_500_000


def check_max_vertices(max_vertices: int) -> int:
    """``max_vertices`` if it is a positive whole number, else a CdtError naming the option."""
    try:
        if isinstance(max_vertices, bool):
            raise TypeError
        max_vertices = operator.index(max_vertices)  # int or numpy integer
    except TypeError:
        raise CdtError(f"--max-vertices must be a whole number, got {max_vertices!r}") from None
    if max_vertices < 1:
        raise CdtError(f"--max-vertices must be positive, got {max_vertices}")
    return max_vertices


def check_vertices(count: int, max_vertices: int, *, raster: bool, when: str) -> None:
    """A CdtError saying how big the map is and what helps when it has over ``max_vertices``
    vertices (``when`` says at which point they were counted)."""
    if count <= max_vertices:
        return
    helps = (
        "--close PX to merge speckle, a larger --simplify EPS"
        if raster
        else "a larger --simplify EPS (map units)"
    )
    raise CdtError(
        f"the free space has {count:,} vertices {when}, more than --max-vertices "
        f"{max_vertices:,} (about {BYTES_PER_VERTEX:,} bytes a vertex); {helps}, or a larger "
        "--max-vertices if the machine has the memory"
    )


#: Peak bytes per pixel of ``cdt distance-field``, measured (docs/robustness.md): the float32
#: field and its encoded copy for data (.npy, .tiff); the colour passes of the heatmap (.png).
FIELD_BYTES_PER_PIXEL = {"data": 10, "picture": 80}
#: A distance field may take at most this much memory (bytes), checked before it is allocated.
MAX_FIELD_BYTES = 2 << 30
_FIELD_NAMES = {"data": "distance field", "picture": "distance heatmap"}


def check_field_pixels(rows: int, cols: int, kind: str, what: str) -> None:
    """A CdtError when a ``rows`` x ``cols`` field of ``kind`` ("data" or "picture") would
    need more than MAX_FIELD_BYTES; ``what`` names the option that sized it."""
    need = rows * cols * FIELD_BYTES_PER_PIXEL[kind]
    if need > MAX_FIELD_BYTES:
        most = MAX_FIELD_BYTES // FIELD_BYTES_PER_PIXEL[kind]
        raise CdtError(
            f"{what} makes a {rows:,} x {cols:,} {_FIELD_NAMES[kind]}, more than the {most:,} "
            f"pixels (about {MAX_FIELD_BYTES / 2**30:g} GiB) it may have: lower it"
        )
