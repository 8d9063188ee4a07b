"""SetInit's memory is bounded by the envelopes it keeps, not by how often they were rewritten.

A star obstacle's fan dissection gives quadratically many envelope pieces, each cutline's
envelope rewritten hundreds of times; the envelope pool (planning/_envelope.pyx) must reclaim the
old copies, so the traced peak per kept piece stays flat as the star grows.
"""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import pytest
from scale_maps import circle_geojson, star_geojson, write_json

import cdt_cli
from cdt_cli.planning.setinit import set_init

START = (1.0, 1.0)
#: Traced bytes per kept piece: the whole of Map.set_init (envelopes, then GetGoal's candidate
#: tables), and the propagation alone (the envelope pool and its output arrays).
INIT_BYTES_PER_PIECE = 800
PROPAGATE_BYTES_PER_PIECE = 150


def _peaks(vertices: int, folder: Path) -> tuple[int, int, int]:
    """(pieces, traced peak of Map.set_init, traced peak of the propagation) on a star."""
    m = cdt_cli.build_map(write_json(star_geojson(vertices), folder / f"star{vertices}.geojson"))
    m.set_init(START)  # build the cell graph outside the traced runs
    peaks = []
    for run in (
        lambda: set_init(m.topology, m._graph, m.locator, tuple(m.to_local(START))),
        lambda: m.set_init(START),
    ):
        tracemalloc.start()
        try:
            result = run()
            peaks.append(tracemalloc.get_traced_memory()[1])
        finally:
            tracemalloc.stop()
    return result.stats["pieces"], peaks[1], peaks[0]


@pytest.fixture(scope="module")
def stars(tmp_path_factory) -> dict[int, tuple[int, int, int]]:
    folder = tmp_path_factory.mktemp("stars")
    return {n: _peaks(n, folder) for n in (1000, 2000, 4000)}


def test_peak_per_piece_is_bounded(stars):
    for n, (pieces, init_peak, propagate_peak) in stars.items():
        assert init_peak <= INIT_BYTES_PER_PIECE * pieces, (n, pieces, init_peak)
        assert propagate_peak <= PROPAGATE_BYTES_PER_PIECE * pieces, (n, pieces, propagate_peak)


def test_peak_grows_with_the_pieces_kept(stars):
    """Bytes per kept piece stay flat as the star grows: within 1.3x for the whole init, and
    within 2x for the propagation alone, whose peak is the pool at some point of its capacity
    doubling (between one and two rows a live piece) beside the output arrays."""
    sizes = sorted(stars)
    for a, b in zip(sizes, sizes[1:], strict=False):
        pieces_ratio = stars[b][0] / stars[a][0]
        assert pieces_ratio > 2  # the fan's envelopes do grow faster than the vertices
        for k, slack in ((1, 1.3), (2, 2.0)):
            assert stars[b][k] / stars[a][k] <= slack * pieces_ratio, (a, b, stars[a], stars[b])


@pytest.fixture(scope="module")
def fans(tmp_path_factory) -> dict[str, dict[int, tuple[int, int]]]:
    """(pieces, traced peak of Map.set_init) on circles and stars of 1k, 2k and 4k vertices."""
    folder = tmp_path_factory.mktemp("fans")
    out: dict[str, dict[int, tuple[int, int]]] = {}
    for kind, doc in (("circle", circle_geojson), ("star", star_geojson)):
        out[kind] = {}
        for n in (1000, 2000, 4000):
            m = cdt_cli.build_map(write_json(doc(n), folder / f"{kind}{n}.geojson"))
            m.set_init(START)  # build the cell graph outside the traced run
            tracemalloc.start()
            try:
                pieces = m.set_init(START).stats["pieces"]
                out[kind][n] = pieces, tracemalloc.get_traced_memory()[1]
            finally:
                tracemalloc.stop()
    return out


@pytest.mark.parametrize("kind", ["circle", "star"])
def test_peak_on_fans_grows_at_most_2_5x_per_doubling(fans, kind):
    """Issue #24: with the Steiner rings (mesh/fans.py) a round obstacle's or a star's
    envelopes keep n log n pieces, so SetInit's traced peak grows about 2.2x as the vertices
    double (without the rings: about 4x, the pieces being quadratic)."""
    runs = fans[kind]
    sizes = sorted(runs)
    for a, b in zip(sizes, sizes[1:], strict=False):
        assert runs[b][1] <= 2.5 * runs[a][1], (kind, a, b, runs)
        assert runs[b][0] <= 2.5 * runs[a][0], (kind, a, b, runs)
