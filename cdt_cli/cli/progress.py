"""Progress of a long command on stderr: which stage runs, and for how long.

The library reports progress by calling ``progress(message)`` as each stage starts (the build
in ``build``, ``polygons`` and ``api.build_map``); ``Stages`` is that callable for the command
line. A stage that takes at least ``SECONDS`` (about a second; ``CDT_PROGRESS_SECONDS``
overrides it) is shown: in a terminal as a live line with a moving bar and the seconds so far,
left in place with its final time when the stage ends; otherwise (a log, a pipe) as one plain
line when it ends, ``cdt: convex dissection ... 2.1 s``. Quick stages print nothing, so a small
map builds silently. Only the standard library: the command line imports this early.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from typing import TextIO

#: A stage is shown once it has run this long (seconds).
SECONDS = 1.0
_REDRAW = 0.2  # seconds between redraws of the live line
_BAR = 12  # width of the moving bar


def _threshold() -> float:
    """``CDT_PROGRESS_SECONDS`` read by the strict parser; unreadable, the default (progress
    is no reason to refuse a run)."""
    from cdt_cli.numbers import problem

    text = os.environ.get("CDT_PROGRESS_SECONDS", "")
    return max(0.0, float(text)) if text and problem(text) is None else SECONDS


class Stages:
    """``progress(message)`` for the command line: each call ends the running stage and
    starts the next; ``done()`` (or leaving a ``with`` block) ends the last. Silent when not
    ``enabled`` (``--quiet``)."""

    def __init__(
        self, enabled: bool = True, stream: TextIO | None = None, *, live: bool | None = None
    ) -> None:
        self.enabled = enabled
        self.stream = sys.stderr if stream is None else stream
        self.live = _isatty(self.stream) if live is None else live
        self.threshold = _threshold()
        self._stage: str | None = None
        self._t0 = 0.0
        self._drawn = False
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._ticker: threading.Thread | None = None

    def __call__(self, message: str) -> None:
        if not self.enabled:
            return
        with self._lock:
            self._end(show=True)
            self._stage, self._t0 = message, time.perf_counter()
        if self.live and self._ticker is None:
            self._ticker = threading.Thread(target=self._tick, daemon=True)
            self._ticker.start()

    def note(self, line: str) -> None:
        """A message of its own (not a stage), printed now without breaking the live line."""
        with self._lock:
            self._clear()
            print(line, file=self.stream, flush=True)

    def done(self, *, show: bool = True) -> None:
        """End the last stage (shown if it was slow; only cleared when ``show`` is False)."""
        with self._lock:
            self._end(show=show)
            self._stage = None
        self._wake.set()
        if self._ticker is not None:
            self._ticker.join()
            self._ticker = None
            self._wake.clear()

    def __enter__(self) -> Stages:
        return self

    def __exit__(self, kind, value, tb) -> None:
        self.done(show=kind is None)  # an error's message follows on a clean line

    def _end(self, *, show: bool) -> None:
        if self._stage is None:
            return
        seconds = time.perf_counter() - self._t0
        self._clear()
        if show and seconds >= self.threshold:
            print(f"cdt: {self._stage} ... {seconds:.1f} s", file=self.stream, flush=True)

    def _clear(self) -> None:
        if self._drawn:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._drawn = False

    def _tick(self) -> None:
        step = 0
        while not self._wake.wait(_REDRAW):
            with self._lock:
                if self._stage is None:
                    continue
                seconds = time.perf_counter() - self._t0
                if seconds < self.threshold:
                    continue
                step += 1
                self.stream.write(f"\r\033[Kcdt: {_bar(step)} {self._stage} ... {seconds:.1f} s")
                self.stream.flush()
                self._drawn = True


def _bar(step: int) -> str:
    """A block bouncing in a bar: the stages do not say how far along they are."""
    span = 2 * (_BAR - 3)
    at = step % span
    at = at if at <= _BAR - 3 else span - at
    return "[" + " " * at + "===" + " " * (_BAR - 3 - at) + "]"


def _isatty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
