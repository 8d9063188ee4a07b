"""Rows of a raster in bands, one thread a band: the compiled kernels release the GIL while
they run, so every core works on its own rows (no process pool, no copies)."""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numpy as np

# Bands per core: a few more than the cores, so that a band of costlier rows does not leave a
# core idle.
BANDS_PER_CPU = 4
# Work (in the caller's cost units, about a pixel each) below which a pool costs more than it
# saves.
MIN_PARALLEL_COST = 1 << 20


def for_row_bands(
    work: Callable[[slice], None], cost: np.ndarray, *, stop: np.ndarray | None = None
) -> None:
    """Call ``work(rows)`` for bands of rows of about equal total ``cost`` (one value a row),
    in threads when there is enough of it. On an interrupt, bands not yet started are
    dropped and ``stop[0]`` is set (bands that watch it end early) before waiting for the
    running ones."""
    cpus = os.cpu_count() or 1
    total = np.cumsum(cost, dtype=np.float64)
    if cpus == 1 or not len(total) or total[-1] < MIN_PARALLEL_COST:
        work(slice(0, len(cost)))
        return
    parts = BANDS_PER_CPU * cpus
    cut = np.searchsorted(total, total[-1] * np.arange(1, parts) / parts)
    edges = np.unique(np.r_[0, cut, len(cost)]).tolist()
    spans = [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    pool = ThreadPoolExecutor(max_workers=cpus)
    try:
        for _ in pool.map(work, spans):
            pass
    except BaseException:
        if stop is not None:
            stop[0] = 1
        raise
    finally:
        pool.shutdown(cancel_futures=True)
