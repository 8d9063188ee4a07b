"""A cache of built maps and SetInit results, so that planning again on the same map is instant.

Entries are keyed by content, never by path: the key of a map is the SHA-256 of the input's raw
bytes (for a ROS YAML, the YAML and its image), its file extension, every option that changes
the result and the cdt and file-format versions; the key of an init adds the start. The raw
bytes are hashed without decoding the image, so deciding a hit costs a read and a hash.

Layout under the cache folder (``$XDG_CACHE_HOME/cdt``, else ``~/.cache/cdt``)::

    <map key>/map.cdtmap            the built map
    <map key>/map.json              what it was built from (for ``cdt cache list``)
    <map key>/init-<init key>.cdtinit and .json   one per start

Every file is written atomically, so two processes filling the same entry both succeed (the
last rename wins, both contents are valid). A cached file is always verified on load (the
container's checksum); a damaged one is rebuilt, never trusted.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from cdt_cli import __version__
from cdt_cli.errors import CdtError
from cdt_cli.formats import cdtinit, cdtmap
from cdt_cli.formats.container import atomic_write_bytes

KEY_CHARS = 32  # hex digits of a key kept in names: 128 bits, no practical collision
MAP_FILE = "map.cdtmap"
_ENTRY_DIR = re.compile(rf"^[0-9a-f]{{{KEY_CHARS}}}$")
_ENTRY_FILE = re.compile(
    rf"^(map\.(cdtmap|json)|init-[0-9a-f]{{{KEY_CHARS}}}\.(cdtinit|json)|\..+\.tmp)$"
)

Progress = Callable[[str], None] | None


def default_cache_dir(env: Mapping[str, str] = os.environ) -> Path:
    """``$XDG_CACHE_HOME/cdt`` (an absolute XDG_CACHE_HOME only, as the XDG spec says), else
    ``~/.cache/cdt``."""
    xdg = env.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "cdt"


def input_files(source: Path, data: bytes) -> list[Path]:
    """The files whose bytes determine the map: the source, plus a ROS YAML's image.

    A YAML that cannot be parsed or names no readable image yields only itself: building will
    then fail with the reader's own message, so no entry is ever stored under such a key.
    """
    from cdt_cli.input import detect_kind

    if detect_kind(source, data) != "ros":
        return [source]
    import yaml

    try:
        doc = yaml.safe_load(data)
    except yaml.YAMLError:
        return [source]
    image = doc.get("image") if isinstance(doc, dict) else None
    if not isinstance(image, str) or not image.strip():
        return [source]
    path = Path(image.strip())
    path = path if path.is_absolute() else source.parent / path
    return [source, path] if path.is_file() else [source]


def input_digest(source: str | os.PathLike) -> str:
    """SHA-256 of the raw bytes of the input file(s), each framed by its length."""
    from cdt_cli.input import read_file

    source = Path(source)
    try:
        data = read_file(source)
    except CdtError as e:
        raise CdtError(f"{source}: {e}") from None
    h = hashlib.sha256()
    for i, path in enumerate(input_files(source, data)):
        try:
            chunk = data if i == 0 else path.read_bytes()
        except OSError:
            chunk = b""  # vanished meanwhile: the build reports it
        h.update(len(chunk).to_bytes(8, "little"))
        h.update(chunk)
    return h.hexdigest()


def _hash(doc: dict) -> str:
    text = json.dumps(doc, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_CHARS]


def map_key(digest: str, suffix: str, options: Mapping[str, object]) -> str:
    """Key of a built map: input bytes, extension (it picks the reader), options, versions.

    ``options`` are the build options as given (None = the file's or the default value): an
    unset option and its default value give two keys for one result, which only costs a build.
    """
    return _hash(
        {
            "input": digest,
            "suffix": suffix.lower(),
            "options": dict(options),
            "cdt": __version__,
            "formats": [cdtmap.VERSION, cdtinit.VERSION],
        }
    )


def init_key(map_key: str, start: tuple[float, float], snap: bool) -> str:
    """Key of a SetInit result: the map's key, the start (exact float bits) and the snap flag."""
    return _hash({"map": map_key, "start": [float(v).hex() for v in start], "snap": bool(snap)})


@dataclass(frozen=True)
class Entry:
    """Where one (map, start) pair lives in a cache folder."""

    root: Path
    map_key: str
    init_key: str

    @property
    def folder(self) -> Path:
        return self.root / self.map_key

    @property
    def map_file(self) -> Path:
        return self.folder / MAP_FILE

    @property
    def init_file(self) -> Path:
        return self.folder / f"init-{self.init_key}.cdtinit"

    def is_filled(self) -> bool:
        """Both files exist (they may still be damaged: loading verifies them)."""
        return self.map_file.is_file() and self.init_file.is_file()


def entry_for(
    source: str | os.PathLike,
    start: tuple[float, float],
    options: Mapping[str, object],
    *,
    snap: bool = False,
    root: str | os.PathLike | None = None,
) -> Entry:
    """The cache entry for planning from ``start`` on ``source`` built with ``options``."""
    source = Path(source)
    mkey = map_key(input_digest(source), source.suffix, options)
    folder = Path(root) if root is not None else default_cache_dir()
    return Entry(folder, mkey, init_key(mkey, start, snap))


def _say(progress: Progress, message: str) -> None:
    if progress is not None:
        progress(message)


def _write_json(path: Path, doc: dict) -> None:
    atomic_write_bytes(path, json.dumps(doc, allow_nan=False).encode())


def fill(
    entry: Entry,
    source: str | os.PathLike,
    start: tuple[float, float],
    options: Mapping[str, object],
    *,
    snap: bool = False,
    progress: Progress = None,
) -> None:
    """Make ``entry`` hold a valid map and init: reuse what verifies, build what is missing or
    damaged (a damaged or mismatched file is replaced, never trusted)."""
    from cdt_cli import api

    if entry.is_filled():
        try:
            api.load_init(entry.init_file, map_path=entry.map_file)
            _say(progress, "map and SetInit from the cache")
            return
        except CdtError as e:  # only cache files are read here: damaged, stale or mismatched
            _say(progress, f"cache entry is damaged ({e}); repairing it")
    try:
        entry.folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise CdtError(f"cache folder {entry.root}: {e.strerror or e}") from None
    m = None
    if entry.map_file.is_file():
        try:
            m = api.load_map(entry.map_file)
            _say(progress, "map from the cache")
        except CdtError as e:
            _say(progress, f"cached map is damaged ({e}); rebuilding")
    if m is None:
        _say(progress, f"building the map of {Path(source).name} (not in the cache)")
        m = api.build_map(source, progress=progress, **options)
        m.save(entry.map_file)
        _write_json(
            entry.map_file.with_suffix(".json"),
            {"input": str(Path(source).resolve()), "options": dict(options), "cdt": __version__},
        )
    if entry.init_file.is_file():
        try:
            api.load_init(entry.init_file, map_path=entry.map_file)
            _say(progress, "SetInit from the cache")
            return
        except CdtError as e:
            _say(progress, f"cached SetInit is damaged or stale ({e}); recomputing")
    _say(progress, f"SetInit for start ({start[0]:g}, {start[1]:g}) (not in the cache)")
    init = m.set_init(start, snap=snap)
    if "snapped_from" in init.stats:
        _say(progress, f"start is not free; snapped to ({init.start[0]:g}, {init.start[1]:g})")
    init.save(entry.init_file)
    _write_json(entry.init_file.with_suffix(".json"), {"start": list(init.start), "snap": snap})


def _read_json(path: Path) -> dict:
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def _entry_folders(root: Path) -> list[Path]:
    try:
        return sorted(p for p in root.iterdir() if p.is_dir() and _ENTRY_DIR.match(p.name))
    except FileNotFoundError:
        return []
    except OSError as e:
        raise CdtError(f"cache folder {root}: {e.strerror or e}") from None


def _entry_files(folder: Path) -> list[Path]:
    """Only files this cache writes: clearing a folder given by mistake deletes nothing else."""
    return [p for p in folder.iterdir() if p.is_file() and _ENTRY_FILE.match(p.name)]


def list_entries(root: str | os.PathLike, *, now: float | None = None) -> list[dict]:
    """One dict per cached map: key, input, options, starts, size_bytes, age_seconds (since
    the map was built; None when its map file is missing)."""
    now = time.time() if now is None else now
    out = []
    for folder in _entry_folders(Path(root)):
        files = _entry_files(folder)
        about = _read_json(folder / "map.json")
        starts = [
            _read_json(p).get("start")
            for p in sorted(folder.glob("init-*.json"))
            if p.with_suffix(".cdtinit").is_file()
        ]
        map_file = folder / MAP_FILE
        out.append(
            {
                "key": folder.name,
                "input": about.get("input"),
                "options": about.get("options"),
                "starts": starts,
                "size_bytes": sum(p.stat().st_size for p in files),
                "age_seconds": now - map_file.stat().st_mtime if map_file.is_file() else None,
            }
        )
    return out


def clear(root: str | os.PathLike) -> tuple[int, int]:
    """Delete every cache entry under ``root``: (entries removed, bytes freed).

    Only the files and entry folders this cache creates are touched.
    """
    removed = freed = 0
    for folder in _entry_folders(Path(root)):
        for p in _entry_files(folder):
            try:
                size = p.stat().st_size
                p.unlink()
            except FileNotFoundError:
                continue  # another process cleared it first
            freed += size
        with contextlib.suppress(OSError):  # holds something not ours, or is being refilled
            folder.rmdir()
        removed += 1
    return removed, freed
