"""Helpers shared by the subcommands: points, goal lines, output paths, progress, printing.

The command-line parameters themselves are declared in cdt_cli.cli.params."""

from __future__ import annotations

import contextlib
import json
import os
import select
import stat
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

from cdt_cli.errors import MAX_MAGNITUDE, CdtError, shown
from cdt_cli.numbers import is_number


def parse_point(values: tuple[str, str] | list[str], what: str) -> tuple[float, float]:
    """Two numbers from the command line or a goal, pair or scenario line (plain decimal,
    ``cdt_cli.numbers``), finite, or a CdtError naming the option or line."""
    if len(values) != 2 or not all(isinstance(v, str) and is_number(v) for v in values):
        got = shown(" ".join(map(str, values)), 80)
        raise CdtError(f"{what} must be two numbers X Y (finite, plain decimal), got {got}")
    x, y = (float(v) for v in values)
    if max(abs(x), abs(y)) > MAX_MAGNITUDE:  # no map reaches there; products would overflow
        raise CdtError(f"{what} {x:g} {y:g} is beyond {MAX_MAGNITUDE:g}, outside any map")
    return x, y


def output_path(
    path: Path,
    suffix: str | tuple[str, ...] | None = None,
    *,
    inputs: tuple = (),
    also: tuple = (),
) -> Path:
    """An output file that can be written without harm, checked before any work is done.

    The one rule of every command, for every file it writes (``path`` and ``also``, such as a
    sidecar) against every file it reads (``inputs``; pass the map an init records once it is
    known). Each output's folder must exist; it must not be a folder or a device (an atomic
    rename would replace the device node); its name must be short enough for the temp file
    written beside it; and it must not be one of the inputs (same path, or the same file under
    another name), so that no command overwrites what it reads. ``path``'s name must end in
    ``suffix`` (one of them, if a tuple).
    """
    path = Path(path)
    suffixes = (suffix,) if isinstance(suffix, str) else suffix
    if suffixes and path.suffix.lower() not in suffixes:
        raise CdtError(f"output {shown(path)} should end in {' or '.join(suffixes)}")
    for out in (path, *map(Path, also)):
        try:
            _checked_output(out, inputs)
        except OSError as e:
            raise CdtError(f"output {shown(out)}: {e.strerror or e}") from None
    return path


def _checked_output(path: Path, inputs: tuple) -> None:
    folder = path.parent if str(path.parent) else Path(".")
    name_max = os.pathconf(folder, "PC_NAME_MAX") if folder.is_dir() else 255
    if len(os.fsencode(path.name)) + _TEMP_NAME_EXTRA > name_max:
        longest = name_max - _TEMP_NAME_EXTRA
        raise CdtError(f"output {shown(path)}: file name longer than {longest} bytes")
    if not folder.is_dir():
        raise CdtError(f"output folder {shown(folder)} does not exist")
    if path.is_dir():
        raise CdtError(f"output {shown(path)} is a folder, not a file")
    if path.exists() and not path.is_file():
        raise CdtError(f"output {shown(path)} exists and is not a regular file")
    for source in inputs:
        if source is not None and _same_file(path, Path(source)):
            raise CdtError(f"output {shown(path)} is the input {shown(source)}: not overwriting it")


@contextlib.contextmanager
def atomic_output(path: Path | None) -> Iterator[TextIO]:
    """The text stream a command writes its answers to: standard output, or with ``path`` a
    temporary file beside it that replaces ``path`` when the block ends without an error (and
    is removed when it does not), so that the file is never half written."""
    if path is None:
        yield sys.stdout
        return
    folder = path.parent if str(path.parent) else Path(".")
    out = tempfile.NamedTemporaryFile(  # noqa: SIM115 (closed and renamed below)
        "w", dir=folder, prefix=f".{path.name}.", suffix=".tmp", delete=False
    )
    done = False
    try:
        yield out
        done = True
    finally:
        out.close()
        if done:
            os.replace(out.name, path)
        else:
            os.unlink(out.name)


def map_files(m) -> tuple[Path, ...]:
    """The files behind a loaded map, for ``output_path``'s ``inputs``: its .cdtmap and the
    source it was built from (the path it records, as given and beside the map), so that no
    output replaces the map an init records or the image that map was made of."""
    files = [Path(m.file)] if m.file else []
    source = m.meta.get("source")
    recorded = source.get("path") if isinstance(source, dict) else None
    if isinstance(recorded, str) and recorded:
        files.append(Path(recorded))
        if m.file:
            files.append(Path(m.file).parent / recorded)
    return tuple(files)


_TEMP_NAME_EXTRA = len("..0123456789ab.tmp")  # the atomic write's temp name around the name


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


#: Longest goal line read (characters): a line of two numbers and a comment fits many times.
MAX_GOAL_LINE = 4096


def check_goals_source(source: str) -> None:
    """``-`` (stdin), a regular file or a pipe: a device such as /dev/zero is refused unread."""
    if source == "-":
        return
    try:
        st = os.stat(source)
    except OSError as e:
        raise CdtError(f"goals file {shown(source)}: {e.strerror or e}") from None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISFIFO(st.st_mode)):
        raise CdtError(f"goals file {shown(source)}: not a regular file or a pipe")


def goal_lines(source: str, *, comments: bool = True) -> Iterator[tuple[str, int, str]]:
    """(source, line number, text) of every goal line of a file or of stdin ("-"), comments
    (unless ``comments`` is False: a scenario's map name may hold '#') and blank lines
    skipped; a line longer than MAX_GOAL_LINE or not UTF-8 is an error."""
    return iter(GoalLines(source, comments=comments))


class GoalLines:
    """The goal lines of a file or of stdin ("-"), as ``goal_lines`` gives them.

    From a pipe or a terminal the lines are read straight from the descriptor, so that
    ``waiting()`` can tell, without blocking, that no further line has arrived yet: the caller
    then answers what it has (a query pipe gets each answer at once; a fast producer still gets
    answers in batches). From a regular file ``waiting()`` is always False.
    """

    def __init__(self, source: str, *, comments: bool = True) -> None:
        check_goals_source(source)
        self.source = source
        self.comments = comments
        self.pipe: _PipeReader | None = None

    def waiting(self) -> bool:
        return self.pipe is not None and not self.pipe.ready()

    def __iter__(self) -> Iterator[tuple[str, int, str]]:
        if self.source == "-":
            if sys.stdin is None:
                raise CdtError("--goals -: standard input is closed")
            fd = _fileno(sys.stdin)
            if fd is not None and not stat.S_ISREG(os.fstat(fd).st_mode):
                self.pipe = _PipeReader(fd)
                yield from _lines(self.pipe, "-", self.comments)
                return
            yield from _lines(getattr(sys.stdin, "buffer", sys.stdin), "-", self.comments)
            return
        try:
            fd = os.open(self.source, os.O_RDONLY)
        except OSError as e:
            raise CdtError(f"goals file {shown(self.source)}: {e.strerror or e}") from None
        if stat.S_ISREG(os.fstat(fd).st_mode):
            with open(fd, "rb") as stream:
                yield from _lines(stream, shown(self.source), self.comments)
            return
        try:
            self.pipe = _PipeReader(fd)
            yield from _lines(self.pipe, shown(self.source), self.comments)
        finally:
            os.close(fd)


def _fileno(stream) -> int | None:
    try:
        return stream.fileno()
    except (AttributeError, OSError, ValueError):  # an in-memory stream
        return None


class _PipeReader:
    """readline() on a descriptor with its own buffer, and ready(): is a line at hand now."""

    def __init__(self, fd: int) -> None:
        self.fd, self.buf, self.pos, self.eof = fd, b"", 0, False

    def _fill(self) -> None:
        data = os.read(self.fd, 1 << 16)
        self.buf = self.buf[self.pos :] + data
        self.pos = 0
        self.eof = not data

    def readline(self, limit: int) -> bytes:
        while (
            not self.eof and self.buf.find(b"\n", self.pos) < 0 and len(self.buf) - self.pos < limit
        ):
            self._fill()
        end = self.buf.find(b"\n", self.pos, self.pos + limit)
        end = end + 1 if end >= 0 else min(len(self.buf), self.pos + limit)
        line, self.pos = self.buf[self.pos : end], end
        return line

    def ready(self) -> bool:
        if self.eof or self.buf.find(b"\n", self.pos) >= 0:
            return True
        return bool(select.select([self.fd], [], [], 0)[0])


def _lines(stream, where: str, comments: bool) -> Iterator[tuple[str, int, str]]:
    n = 0
    while True:
        try:
            line = stream.readline(MAX_GOAL_LINE + 1)
        except OSError as e:
            raise CdtError(f"{where}: cannot read ({e.strerror or e})") from None
        if not line:
            return
        n += 1
        if len(line) > MAX_GOAL_LINE:
            raise CdtError(f"{where}:{n}: line longer than {MAX_GOAL_LINE} characters")
        if isinstance(line, bytes):
            try:
                line = line.decode("utf-8")
            except UnicodeDecodeError as e:
                raise CdtError(
                    f"{where}:{n}: not UTF-8 text (byte 0x{line[e.start]:02x} at column "
                    f"{e.start + 1})"
                ) from None
        text = (line.split("#", 1)[0] if comments else line).strip()
        if text:
            yield where, n, text


def parse_goal_line(where: str, n: int, text: str) -> tuple[float, float]:
    """A goal line 'x,y' or 'x y' as a finite point, or a CdtError naming file:line."""
    parts = text.replace(",", " ").split()
    if len(parts) != 2:
        raise CdtError(f"{where}:{n}: expected 'x,y' or 'x y', got {shown(repr(text), 80)}")
    return parse_point(parts, f"{where}:{n}: goal")


def progress_printer(quiet: bool):
    """The stages of a command on stderr, those over about a second (silent when quiet):
    a live line in a terminal, plain lines otherwise (``cdt_cli.cli.progress``)."""
    from cdt_cli.cli.progress import Stages

    return Stages(enabled=not quiet)


def print_json(obj: object) -> None:
    print(json.dumps(obj, allow_nan=False, default=_plain))


def _plain(obj: object) -> object:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


def print_table(title: str, rows: list[tuple[str, object]]) -> None:
    """Aligned 'name  value' lines for people."""
    print(title)
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        if isinstance(v, float):
            v = f"{v:.6g}"
        print(f"  {k:<{width}}  {v}")
