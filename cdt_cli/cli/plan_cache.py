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
last rename wins, both contents are valid). What the cache serves is verified, never trusted:
the container's checksum, the map's source digest and build options against the input's
(recomputed from its bytes, not read from the entry), the init's map id against the map's
content and its start against the one asked for. A mismatch is rebuilt and said once.

Folders are created 0700 (the cache folder and any parent created for it; an existing cache
folder of this user is tightened to 0700) and files 0600; an entry folder that is a symlink is
never followed. Nothing is read that this user did not write: a cache folder or entry folder
owned by another user, or writable by others, is not used (said once; the plan is then made in
a private temporary folder), and an entry file not owned by this user or writable by others
is rebuilt like a damaged one. The cache has a size cap (``--cache-max``, ``$CDT_CACHE_MAX``,
default 2 GB): after a plan, the least recently used entries are removed until it fits,
sparing any entry used in the last ``EVICT_GRACE_SECONDS`` (another plan may be reading it).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import stat
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from cdt_cli.budget import DEFAULT_MAX_PIECES
from cdt_cli.errors import CdtError, FileFormatError, point_text, shown
from cdt_cli.io import cdtinit, cdtmap
from cdt_cli.io.container import atomic_write_bytes
from cdt_cli.numbers import problem
from cdt_cli.version import version

if TYPE_CHECKING:
    from cdt_cli.cli.progress import Stages

KEY_CHARS = 32  # hex digits of a key kept in names: 128 bits, no practical collision
MAP_FILE = "map.cdtmap"
#: Written in the cache folder (https://bford.info/cachedir/): backup tools skip the folder,
#: and ``clear`` only empties a folder that carries it, i.e. one this cache created.
TAG_FILE = "CACHEDIR.TAG"
_TAG = b"Signature: 8a477f597d28d172789f06886806bc55\n# cdt plan cache (cdt cache clear)\n"
DEFAULT_MAX_BYTES = 2_000_000_000
MAX_SIZE = float(2**62)  # a cap above this is no cap: refused rather than overflowing
MAX_ENV = "CDT_CACHE_MAX"
#: An entry used this recently is never evicted: a concurrent plan may be about to read it.
EVICT_GRACE_SECONDS = 60.0
_DIR_MODE, _FILE_MODE = 0o700, 0o600
_ENTRY_DIR = re.compile(rf"^[0-9a-f]{{{KEY_CHARS}}}$")
_ENTRY_FILE = re.compile(
    rf"^(map\.(cdtmap|json)|init-[0-9a-f]{{{KEY_CHARS}}}\.(cdtinit|json)|\..+\.tmp)$"
)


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
    from cdt_cli.io.readers import detect_kind

    if detect_kind(source, data) != "ros":
        return [source]
    import yaml

    try:
        doc = yaml.safe_load(data)
    except (yaml.YAMLError, RecursionError):
        return [source]
    image = doc.get("image") if isinstance(doc, dict) else None
    if not isinstance(image, str) or not image.strip():
        return [source]
    path = Path(image.strip())
    path = path if path.is_absolute() else source.parent / path
    return [source, path]


@dataclass(frozen=True)
class Digests:
    """Of an input's raw bytes: ``key`` (each file framed by its length) names the entry;
    ``source`` (the files' bytes back to back) is what a map built from them records."""

    key: str
    source: str


def input_digests(source: str | os.PathLike) -> Digests:
    """Both digests of the input file(s), each read with the readers' own bounds."""
    from cdt_cli.io.readers import read_file

    source = Path(source)
    key, plain = hashlib.sha256(), hashlib.sha256()
    data = _read(source, read_file)
    for i, path in enumerate(input_files(source, data)):
        try:
            chunk = data if i == 0 else read_file(path)
        except CdtError:
            chunk = b""  # missing or unreadable: the build reports it, nothing is stored
        key.update(len(chunk).to_bytes(8, "little"))
        key.update(chunk)
        plain.update(chunk)
    return Digests(key.hexdigest(), plain.hexdigest())


def input_digest(source: str | os.PathLike) -> str:
    """SHA-256 of the raw bytes of the input file(s), each framed by its length."""
    return input_digests(source).key


def _read(source: Path, read_file) -> bytes:
    try:
        return read_file(source)
    except CdtError as e:
        raise CdtError(f"{shown(source)}: {e}") from None


def _hash(doc: dict) -> str:
    text = json.dumps(doc, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_CHARS]


def map_key(digest: str, suffix: str, options: Mapping[str, object]) -> str:
    """Key of a built map: input bytes, extension (it picks the reader), options, versions.

    ``options`` are the build options as given (None = the file's or the default value): an
    unset option and its default value give two keys for one result, which only costs a build.
    A non-finite number (``--inflate nan``) is refused here, naming the option.
    """
    for name, value in options.items():
        if isinstance(value, float) and not math.isfinite(value):
            raise CdtError(f"--{name.replace('_', '-')} must be a finite number, got {value}")
    return _hash(
        {
            "input": digest,
            "suffix": suffix.lower(),
            "options": dict(options),
            "cdt": version(),
            "formats": [cdtmap.VERSION, cdtinit.VERSION],
        }
    )


Starts = tuple[float, float] | Sequence[tuple[float, float]]


def start_list(starts: Starts) -> list[tuple[float, float]]:
    """One start (x, y) or several, as a list of starts."""
    if len(starts) == 2 and all(isinstance(v, int | float) for v in starts):
        return [(float(starts[0]), float(starts[1]))]
    return [(float(x), float(y)) for x, y in starts]


def init_key(map_key: str, starts: Starts, snap: bool) -> str:
    """Key of a SetInit result: the map's key, the start or starts (exact float bits, in
    order) and the snap flag."""
    bits = [[float(v).hex() for v in start] for start in start_list(starts)]
    where = {"start": bits[0]} if len(bits) == 1 else {"starts": bits}
    return _hash({"map": map_key, **where, "snap": bool(snap)})


@dataclass(frozen=True)
class Entry:
    """Where one (map, starts) pair lives in a cache folder, and what it must hold."""

    root: Path
    map_key: str
    init_key: str
    source_sha256: str = ""  # recomputed from the input: the entry's map must record it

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
        return _is_regular(self.map_file) and _is_regular(self.init_file)


def entry_for(
    source: str | os.PathLike,
    starts: Starts,
    options: Mapping[str, object],
    *,
    snap: bool = False,
    root: str | os.PathLike | None = None,
) -> Entry:
    """The cache entry for planning from ``starts`` (one SetInit from all of them) on
    ``source`` built with ``options``."""
    source = Path(source)
    digests = input_digests(source)
    mkey = map_key(digests.key, source.suffix, options)
    folder = Path(root) if root is not None else default_cache_dir()
    return Entry(folder, mkey, init_key(mkey, starts, snap), digests.source)


def _say(progress: Stages | None, message: str) -> None:
    """A notice of what the cache does (a hit, a miss, a repair): shown at once, after the
    stage before it ends."""
    if progress is not None:
        progress.done()
        progress.note(f"cdt: {message}")


def _stage(progress: Stages | None, name: str) -> None:
    """A stage of the work: timed, shown as build-map shows its stages (when slow)."""
    if progress is not None:
        progress(name)


def _is_regular(path: Path) -> bool:
    """A regular file, not a symlink to one (nothing in an entry is followed)."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def _foreign(st: os.stat_result) -> str | None:
    """Why a file or folder with this status was not written by this cache for this user."""
    if st.st_uid != os.getuid():
        return "is owned by another user"
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return "is writable by others"
    return None


def _trusted_file(path: Path) -> bool:
    """``path`` is a regular file of this user that no one else can write (else it is not read:
    another user could have planted it, with its digests recomputed)."""
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISREG(st.st_mode) and _foreign(st) is None


def make_private_folder(folder: Path) -> None:
    """Create ``folder`` and every missing parent 0700; an existing ``folder`` of this user
    is tightened to 0700. OSError when that fails."""
    missing = []
    at = folder
    while not at.exists() and at != at.parent:
        missing.append(at)
        at = at.parent
    for path in reversed(missing):
        with contextlib.suppress(FileExistsError):  # another plan made it just now
            os.mkdir(path, _DIR_MODE)
    st = os.stat(folder)
    if st.st_uid == os.getuid() and stat.S_IMODE(st.st_mode) != _DIR_MODE:
        os.chmod(folder, _DIR_MODE)


def _untrusted(entry: Entry) -> str | None:
    """Why ``entry`` must not be used (its cache folder or entry folder is another user's, or
    others can write it), or None; the cache folder is created or tightened first."""
    try:
        make_private_folder(entry.root)
        why = _foreign(os.stat(entry.root))
        if why:
            return f"cache folder {shown(entry.root)} {why}"
        try:
            st = os.lstat(entry.folder)
        except FileNotFoundError:
            return None
        if stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid():
            os.chmod(entry.folder, _DIR_MODE)  # ours: tightened, its files are checked one by one
            return None
        why = _foreign(st) if stat.S_ISDIR(st.st_mode) else None
        return f"cache entry {shown(entry.folder)} {why}" if why else None
    except OSError as e:
        return f"cache folder {shown(entry.root)}: {e.strerror or e}"


@contextlib.contextmanager
def trusted(entry: Entry, warn: Callable[[str], None]):
    """``entry`` if this user alone can have written it; else (said once through ``warn``)
    the same entry in a private temporary folder, removed afterwards."""
    why = _untrusted(entry)
    if why is None:
        yield entry
        return
    import shutil
    import tempfile

    warn(f"{why}: not used (planning without the cache)")
    folder = tempfile.mkdtemp(prefix="cdt-plan-")
    try:
        yield Entry(Path(folder), entry.map_key, entry.init_key, entry.source_sha256)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _write_json(path: Path, doc: dict) -> None:
    atomic_write_bytes(path, json.dumps(doc, allow_nan=False).encode(), mode=_FILE_MODE)


def _private(path: Path) -> None:
    """A file this cache just wrote (through the map and init writers) made 0600."""
    try:
        os.chmod(path, _FILE_MODE)
    except OSError as e:
        raise CdtError(f"cache file {shown(path)}: {e.strerror or e}") from None


def check_map(m, entry: Entry, options: Mapping[str, object]) -> None:
    """Refuse a cached map not built from this input with these options (FileFormatError).

    The source digest is the one recomputed from the input's bytes, so a valid map of another
    input copied into the entry is caught; each option given must equal what the map records.
    """
    source = m.meta.get("source")
    recorded = source.get("sha256") if isinstance(source, dict) else None
    if entry.source_sha256 and recorded != entry.source_sha256:
        raise FileFormatError("its map was built from another input")
    params = m.meta.get("params")
    params = params if isinstance(params, dict) else {}
    for name, value in options.items():
        if value is None or (name not in params and name != "close"):
            continue  # left to the file or default, or not an option of this kind of map
        stored = params.get(name, 0)
        if stored != value:
            raise FileFormatError(f"its map was built with {name}={stored!r}, not {value!r}")


def check_init(init, starts: Starts, snap: bool) -> None:
    """Refuse a cached init made for other starts (its map is checked by ``load_init``)."""
    asked = [list(start) for start in start_list(starts)]
    moved = init.stats.get("snapped_from") if isinstance(init.stats, dict) else None
    if len(asked) == 1:
        moved = {"0": moved} if moved is not None else {}
    moved = moved if isinstance(moved, dict) else {}
    got = init.starts.tolist()
    if len(got) != len(asked) or any(
        g != a and not (snap and moved.get(str(k)) == a)
        for k, (g, a) in enumerate(zip(got, asked, strict=True))
    ):
        if len(asked) == 1:
            raise FileFormatError(f"its SetInit is for start {init.start}, not {tuple(asked[0])}")
        raise FileFormatError(f"its SetInit is for starts {got}, not {asked}")


def fill(
    entry: Entry,
    source: str | os.PathLike,
    starts: Starts,
    options: Mapping[str, object],
    *,
    snap: bool = False,
    progress: Stages | None = None,
    with_init: bool = True,
    max_pieces: int = DEFAULT_MAX_PIECES,
) -> None:
    """Make ``entry`` hold a valid map and init: reuse what verifies, build what is missing,
    damaged or mismatched (replaced, never trusted). Only what was verified or built is left
    in the entry; if building fails, a folder this call created is removed again. Without
    ``with_init`` only the map is made (a goal answered point to point needs no SetInit).
    ``max_pieces``: SetInit's budget (``set-init --max-pieces``)."""
    from cdt_cli import api

    starts = start_list(starts)
    problems: list[str] = []
    m = _cached_map(entry, options, problems)
    if m is not None and _is_regular(entry.init_file) and not _trusted_file(entry.init_file):
        problems.append("SetInit: its file was not written by this user")
    elif m is not None and _is_regular(entry.init_file):
        try:
            init = api.load_init(entry.init_file, map_path=entry.map_file)
            check_init(init, starts, snap)
            _touch(entry.folder)
            _say(progress, "map and SetInit from the cache")
            return
        except CdtError as e:
            problems.append(f"SetInit: {e}")
    if problems:  # said once, whatever was wrong
        _say(progress, f"cache entry is damaged or does not match ({problems[0]}); rebuilding")
    elif m is not None:
        _say(progress, "map from the cache")
    created = _make_entry_folder(entry)
    try:
        if m is None:
            _say(progress, f"building the map of {Path(source).name} (not in the cache)")
            m = api.build_map(source, progress=progress, **options)
        if not with_init:
            m._free_start(starts[0], snap)  # a start that is not free fails here, like SetInit
            if m.file != str(entry.map_file):
                _save_map(m, entry, source, options)
            return
        where = ", ".join(point_text(s) for s in starts)
        if len(starts) == 1:
            _say(progress, f"SetInit for start {where} (not in the cache)")
        else:
            _say(progress, f"SetInit from {len(starts)} starts {where} (not in the cache)")
        _stage(progress, "SetInit")
        init = m.set_init(
            starts[0] if len(starts) == 1 else list(starts), snap=snap, max_pieces=max_pieces
        )
        moved = init.stats.get("snapped_from")
        for k in [] if moved is None else moved if isinstance(moved, dict) else ["0"]:
            start = point_text(init.starts[int(k)].tolist())
            _say(progress, f"start is not free; snapped to {start}")
        _stage(progress, "writing the cache entry")
        if m.file != str(entry.map_file):
            _save_map(m, entry, source, options)
        init.save(entry.init_file)
        _private(entry.init_file)
        sources = {"sources": init.starts.tolist()} if len(starts) > 1 else {}
        about = {"start": list(init.start), **sources, "snap": snap}
        _write_json(entry.init_file.with_suffix(".json"), about)
    except BaseException:
        if created:
            _remove_entry(entry.root, entry.map_key)
        raise


def _save_map(m, entry: Entry, source, options: Mapping[str, object]) -> None:
    m.save(entry.map_file)
    _private(entry.map_file)
    about = {"input": str(Path(source).resolve()), "options": dict(options)}
    _write_json(entry.map_file.with_suffix(".json"), {**about, "cdt": version()})


def _cached_map(entry: Entry, options: Mapping[str, object], problems: list[str]):
    """The entry's map if it verifies, else None (with the reason added to ``problems``)."""
    from cdt_cli import api

    if not _is_regular(entry.map_file):
        return None
    if not _trusted_file(entry.map_file):
        problems.append("map: its file was not written by this user")
        return None
    try:
        m = api.load_map(entry.map_file)
        check_map(m, entry, options)
        return m
    except CdtError as e:
        problems.append(f"map: {e}")
        return None


def _make_entry_folder(entry: Entry) -> bool:
    """Create the cache folder (tagged) and the entry folder, 0700; True if the entry folder
    is new. An entry path that is a symlink (or anything but a folder) is replaced."""
    try:
        make_private_folder(entry.root)
        tag = entry.root / TAG_FILE
        if not _is_regular(tag):
            atomic_write_bytes(tag, _TAG, mode=_FILE_MODE)
        try:
            st = os.lstat(entry.folder)
        except FileNotFoundError:
            st = None
        if st is not None and not stat.S_ISDIR(st.st_mode):
            os.unlink(entry.folder)  # a symlink or file under our entry name: never followed
            st = None
        if st is None:
            try:
                os.mkdir(entry.folder, _DIR_MODE)
            except FileExistsError:  # another plan made it just now
                return False
            return True
        _touch(entry.folder)
        return False
    except OSError as e:
        raise CdtError(f"cache folder {shown(entry.root)}: {e.strerror or e}") from None


def _touch(folder: Path) -> None:
    """Mark an entry as used now (its folder's mtime is its last use)."""
    with contextlib.suppress(OSError):
        os.utime(folder, follow_symlinks=False)


def parse_size(text: str, what: str) -> int:
    """Bytes from '2G', '500MB', '1.5GiB', '10k' or '123' (decimal units, binary with 'i')."""
    m = re.fullmatch(r"\s*([0-9.]+)\s*([kmgt]?)(i?)b?\s*", str(text), re.I | re.ASCII)
    if m is None or problem(m[1]):
        raise CdtError(f"{what} must be a size such as 2G, 500M or 1000000, got {shown(text, 40)}")
    power = "kmgt".find(m[2].lower()) + 1 if m[2] else 0
    size = float(m[1]) * (1024 if m[3] else 1000) ** power
    if size >= MAX_SIZE:
        raise CdtError(f"{what} {shown(text, 40)} is larger than any disk (at most 2**62 bytes)")
    return int(size)


def max_bytes_from(option: str | None, env: Mapping[str, str] = os.environ) -> int:
    """The size cap: ``--cache-max``, else ``$CDT_CACHE_MAX``, else DEFAULT_MAX_BYTES."""
    if option is not None:
        return parse_size(option, "--cache-max")
    if env.get(MAX_ENV):
        return parse_size(env[MAX_ENV], MAX_ENV)
    return DEFAULT_MAX_BYTES


def _read_json(path: Path) -> dict:
    if not _is_regular(path):
        return {}
    try:
        doc = json.loads(path.read_bytes()[: 1 << 20])
    except (OSError, ValueError, RecursionError):
        return {}
    return doc if isinstance(doc, dict) else {}


def _entry_folders(root: Path) -> list[Path]:
    """Real folders (not symlinks) with an entry's name, owned by this user."""
    try:
        with os.scandir(root) as it:
            names = [
                e.name
                for e in it
                if _ENTRY_DIR.match(e.name)
                and e.is_dir(follow_symlinks=False)
                and e.stat(follow_symlinks=False).st_uid == os.getuid()
            ]
    except FileNotFoundError:
        return []
    except OSError as e:
        raise CdtError(f"cache folder {shown(root)}: {e.strerror or e}") from None
    return [root / n for n in sorted(names)]


def _entry_files(folder_fd: int) -> list[tuple[str, int]]:
    """(name, size) of the files this cache writes in an entry: regular files (not symlinks)
    with the names it gives, owned by this user. Anything else is not ours."""
    out = []
    with os.scandir(folder_fd) as it:
        for e in it:
            if _ENTRY_FILE.match(e.name) and e.is_file(follow_symlinks=False):
                st = e.stat(follow_symlinks=False)
                if st.st_uid == os.getuid():
                    out.append((e.name, st.st_size))
    return out


@contextlib.contextmanager
def _open_folder(path: Path):
    """A file descriptor of a real folder (O_NOFOLLOW: a symlink swapped in is refused)."""
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW)
    try:
        yield fd
    finally:
        os.close(fd)


def _entry_size(folder: Path) -> int:
    try:
        with _open_folder(folder) as fd:
            return sum(size for _, size in _entry_files(fd))
    except OSError:
        return 0


def list_entries(root: str | os.PathLike, *, now: float | None = None) -> list[dict]:
    """One dict per cached map: key, input, options, starts, size_bytes, age_seconds (since
    the map was built; None when its map file is missing) and last_used_seconds (since a plan
    last used it)."""
    now = time.time() if now is None else now
    out = []
    for folder in _entry_folders(Path(root)):
        about = _read_json(folder / "map.json")
        starts = [
            _read_json(p).get("start")
            for p in sorted(folder.glob("init-*.json"))
            if _is_regular(p.with_suffix(".cdtinit"))
        ]
        map_file = folder / MAP_FILE
        try:
            used = now - os.lstat(folder).st_mtime
        except OSError:
            continue  # removed meanwhile
        out.append(
            {
                "key": folder.name,
                "input": about.get("input"),
                "options": about.get("options"),
                "starts": starts,
                "size_bytes": _entry_size(folder),
                "age_seconds": now - map_file.lstat().st_mtime if _is_regular(map_file) else None,
                "last_used_seconds": used,
            }
        )
    return out


def _remove_entry(root: Path, name: str) -> int:
    """Remove one entry's files (only ours) and its folder if then empty; bytes freed.

    Everything goes through file descriptors of real folders, so a symlink put in place of
    the folder, or of a file in it, is never followed.
    """
    freed = 0
    try:
        with _open_folder(root) as root_fd:
            try:
                folder_fd = os.open(
                    name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW, dir_fd=root_fd
                )
            except OSError:
                return 0
            try:
                for file_name, size in _entry_files(folder_fd):
                    try:
                        os.unlink(file_name, dir_fd=folder_fd)
                    except FileNotFoundError:
                        continue  # another process removed it first
                    freed += size
            finally:
                os.close(folder_fd)
            with contextlib.suppress(OSError):  # holds something not ours, or is being refilled
                os.rmdir(name, dir_fd=root_fd)
    except OSError as e:
        raise CdtError(f"cache folder {shown(root)}: {e.strerror or e}") from None
    return freed


def clear(root: str | os.PathLike) -> tuple[int, int]:
    """Delete every cache entry under ``root``: (entries removed, bytes freed).

    Only a folder tagged by this cache is emptied, and in it only the entry folders and files
    this cache creates (by name, type and owner; symlinks are never followed).
    """
    root = Path(root)
    folders = _entry_folders(root)
    if folders and not _is_tagged(root):
        raise CdtError(
            f"{shown(root)} is not a cdt cache folder (it has no {TAG_FILE} written by cdt): "
            "nothing removed"
        )
    freed = sum(_remove_entry(root, f.name) for f in folders)
    return len(folders), freed


def _is_tagged(root: Path) -> bool:
    if not _is_regular(root / TAG_FILE):
        return False
    try:
        return (root / TAG_FILE).read_bytes()[: len(_TAG)] == _TAG
    except OSError:
        return False


def evict(
    root: str | os.PathLike, max_bytes: int, *, keep: str = "", now: float | None = None
) -> list[str]:
    """Remove least recently used entries until the cache holds at most ``max_bytes``; the keys
    removed. ``keep`` (the entry just used) and entries used in the last EVICT_GRACE_SECONDS
    stay, so the cap may be exceeded while several plans run at once."""
    root = Path(root)
    if not _is_tagged(root):
        return []
    now = time.time() if now is None else now
    sized = []
    for folder in _entry_folders(root):
        try:
            used = os.lstat(folder).st_mtime
        except OSError:
            continue
        sized.append((used, folder.name, _entry_size(folder)))
    total = sum(size for _, _, size in sized)
    removed = []
    for used, name, size in sorted(sized):
        if total <= max_bytes:
            break
        if name == keep or now - used < EVICT_GRACE_SECONDS:
            continue
        _remove_entry(root, name)
        total -= size
        removed.append(name)
    return removed
