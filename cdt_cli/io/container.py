"""The msgpack document every cdt file is: a header, named numeric arrays and small metadata.

Layout: two msgpack objects back to back.

1. The header map: the caller's keys (format, version, created_by, source_sha256, params, ...)
   followed by ``payload_bytes`` (length of object 2) and, as the very last key, ``sha256``:
   32 raw bytes, the SHA-256 of the whole file with those 32 bytes read as zeros. The digest
   thus covers the header too, so a flipped bit anywhere is caught, and truncation is named
   as such because the expected length is known before hashing.
2. The payload map ``{"arrays": {name: {"dtype", "shape", "data"}}, "meta": {...}}`` with each
   array's data as raw little-endian bytes.

Only numpy and msgpack are imported: the query command loads map files and must start fast.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import secrets
import stat
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import msgpack
import numpy as np

from cdt_cli.errors import CdtError, FileFormatError, shown

_DIGEST_KEY = "sha256"
_LENGTH_KEY = "payload_bytes"
_RESERVED = (_DIGEST_KEY, _LENGTH_KEY)
_DIGEST_LEN = 32
_NUMERIC_KINDS = "biufc"
_MAX_NDIM = 32
_HEADER_CHUNK = 1 << 16


@dataclass
class Document:
    """One cdt file in memory. Arrays loaded from a file are read-only views of its bytes."""

    header: dict  # format, version, created_by, source_sha256, params (+ format-specific keys)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)  # small JSON-like data (summary, frame, paths)


def atomic_write_bytes(
    path: str | Path, *chunks: bytes | bytearray | memoryview, mode: int = 0o666
) -> None:
    """Write ``chunks`` to ``path`` so that readers see the old file or the new one, never a mix.

    The bytes go to a temp file in the same folder (same file system, so the rename is atomic),
    are fsynced, then renamed over the target. Any failure (even an interrupt) removes the temp
    file; an OS error becomes CdtError naming the path, since an unwritable output is a user
    problem. ``mode`` is the new file's permissions (less the umask).
    """
    path = Path(path)
    tmp = _write_temp(path, chunks, mode)
    _rename(tmp, path)
    _fsync_dir(path.parent)


def atomic_write_pair(
    path: str | Path, data: bytes | memoryview, sidecar: str | Path, side: bytes
) -> None:
    """Write a file and its sidecar as one unit: both go to temp names first, then the file is
    renamed and the sidecar last, so a sidecar never describes another run's file. When the
    sidecar cannot follow (a full disk, an interrupt), the old sidecar is removed rather than
    left beside the new file."""
    path, sidecar = Path(path), Path(sidecar)
    tmp = _write_temp(path, (data,), 0o666)
    try:
        tmp_side = _write_temp(sidecar, (side,), 0o666)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:
        _rename(tmp, path)
    except BaseException:
        tmp_side.unlink(missing_ok=True)
        raise
    try:
        _rename(tmp_side, sidecar)
    except BaseException:
        sidecar.unlink(missing_ok=True)
        raise
    _fsync_dir(path.parent)


def _write_temp(path: Path, chunks, mode: int) -> Path:
    """The fsynced temp file beside ``path`` holding ``chunks`` (removed on any failure)."""
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    except OSError as exc:
        raise CdtError(f"cannot write {shown(path)}: {exc.strerror}") from exc
    try:
        with os.fdopen(fd, "wb") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            os.fsync(f.fileno())
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise CdtError(f"cannot write {shown(path)}: {exc.strerror or exc}") from exc
        raise
    return tmp


def _rename(tmp: Path, path: Path) -> None:
    """``tmp`` renamed over ``path`` (atomic); on failure ``tmp`` is removed."""
    try:
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise CdtError(f"cannot write {shown(path)}: {exc.strerror or exc}") from exc
        raise


def _fsync_dir(folder: Path) -> None:
    """Make the rename itself durable (best effort: not every platform can open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _meta_default(obj: object) -> object:
    """Let numpy scalars through as plain numbers; anything else is a programming error."""
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot store {type(obj).__name__} in a cdt file header or meta")


def _array_parts(packer: msgpack.Packer, name: str, a: np.ndarray) -> list:
    """The payload bytes of one array entry ``{"dtype", "shape", "data"}``, its data a view of
    the array itself (no copy of it is packed)."""
    a = np.asarray(a)
    if a.dtype.kind not in _NUMERIC_KINDS or a.dtype.fields is not None:
        raise TypeError(f"array {name!r} has non-numeric dtype {a.dtype}")
    a = np.asarray(a, dtype=a.dtype.newbyteorder("<"), order="C")  # keeps 0-d arrays 0-d
    data = memoryview(a).cast("B") if a.size else memoryview(b"")
    head = packer.pack(name) + packer.pack_map_header(3)
    head += packer.pack("dtype") + packer.pack(a.dtype.str)
    head += packer.pack("shape") + packer.pack(list(a.shape)) + packer.pack("data")
    return [head + _bin_header(data.nbytes), data]


def _bin_header(n: int) -> bytes:
    """The msgpack bin header of ``n`` bytes, as msgpack packs one (the smallest format that
    holds n): msgpack has no call that packs the header without copying the bytes behind it."""
    if n < 1 << 8:
        return b"\xc4" + n.to_bytes(1, "big")
    if n < 1 << 16:
        return b"\xc5" + n.to_bytes(2, "big")
    if n < 1 << 32:
        return b"\xc6" + n.to_bytes(4, "big")
    raise ValueError(f"an array of {n} bytes is too large for a cdt file")


def _encode_parts(doc: Document) -> list:
    """The file's bytes in parts: the header, then the payload's, with each array's data a view
    of the array, so that writing a file needs no copy of its arrays (a SetInit's file is most
    of its memory)."""
    header = dict(doc.header)
    if not isinstance(header.get("format"), str) or not header["format"]:
        raise ValueError("a document header needs a non-empty 'format' string")
    if not isinstance(header.get("version"), int) or header["version"] < 1:
        raise ValueError("a document header needs an integer 'version' >= 1")
    if any(key in header for key in _RESERVED):
        raise ValueError(f"header keys {_RESERVED} are reserved")
    packer = msgpack.Packer(default=_meta_default, use_bin_type=True)
    # {"arrays": {name: entry, ...}, "meta": meta}, packed as msgpack packs that map
    payload = [packer.pack_map_header(2) + packer.pack("arrays")]
    payload.append(packer.pack_map_header(len(doc.arrays)))
    for name, a in doc.arrays.items():
        payload += _array_parts(packer, name, a)
    payload.append(packer.pack("meta") + packer.pack(doc.meta))
    header[_LENGTH_KEY] = sum(memoryview(p).nbytes for p in payload)
    header[_DIGEST_KEY] = bytes(_DIGEST_LEN)
    head = bytearray(packer.pack(header))
    digest = hashlib.sha256(head)
    for part in payload:
        digest.update(part)
    head[-_DIGEST_LEN:] = digest.digest()
    return [bytes(head), *payload]


def encode_document(doc: Document) -> bytes:
    """The file bytes of ``doc`` (see the module docstring for the layout)."""
    return b"".join(_encode_parts(doc))


def write_document(path: str | Path, doc: Document) -> None:
    """Write ``doc`` atomically: a crash leaves the old file or the new one, never a torn file."""
    atomic_write_bytes(path, *_encode_parts(doc))


def _unpack_header(data: memoryview, name: str) -> tuple[object, int]:
    """The header object and the offset just past it, feeding only as many bytes as it needs.

    Limits bound every length by the file size, so a hostile file cannot make us allocate more
    than it could hold.
    """
    limit = len(data)
    unpacker = msgpack.Unpacker(
        raw=False,
        strict_map_key=False,
        max_buffer_size=limit,
        max_bin_len=limit,
        max_str_len=limit,
        max_array_len=limit,
        max_map_len=limit,
        max_ext_len=0,
    )
    fed = 0
    while True:
        chunk = data[fed : fed + _HEADER_CHUNK]
        unpacker.feed(chunk)
        fed += len(chunk)
        try:
            return unpacker.unpack(), unpacker.tell()
        except msgpack.OutOfData:
            if fed >= limit:
                raise FileFormatError(f"{name}: truncated header") from None
        except (ValueError, TypeError, msgpack.UnpackException) as exc:
            raise FileFormatError(f"{name}: not a cdt file (unreadable header: {exc})") from None


def _unpack_payload(data: memoryview, name: str) -> object:
    """The payload object; it must fill ``data`` exactly (unpackb bounds lengths by its size)."""
    try:
        return msgpack.unpackb(data, raw=False, strict_map_key=False, max_ext_len=0)
    except (ValueError, TypeError, msgpack.UnpackException) as exc:
        raise FileFormatError(f"{name}: corrupt payload ({exc})") from None


def _check_header(header: object, name: str, fmt: str, max_version: int) -> dict:
    if not isinstance(header, dict) or not isinstance(header.get("format"), str):
        raise FileFormatError(f"{name}: not a cdt file (no format in its header)")
    if header["format"] != fmt:
        raise FileFormatError(f"{name}: is a {header['format']!r} file, not a {fmt!r} file")
    version = header.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise FileFormatError(f"{name}: bad {fmt} version {version!r}")
    if version > max_version:
        raise FileFormatError(
            f"{name}: made by a newer cdt ({fmt} version {version}; "
            f"this cdt reads up to version {max_version})"
        )
    return header


def _verify(data: memoryview, head_end: int, header: dict, name: str) -> None:
    """Check length and digest of the whole file before any payload byte is trusted."""
    digest = header.get(_DIGEST_KEY)
    length = header.get(_LENGTH_KEY)
    if (
        not isinstance(digest, bytes)
        or len(digest) != _DIGEST_LEN
        or not isinstance(length, int)
        or length < 0
        or data[head_end - _DIGEST_LEN : head_end] != digest
    ):
        raise FileFormatError(f"{name}: corrupt header (no valid checksum)")
    expected = head_end + length
    if len(data) < expected:
        raise FileFormatError(f"{name}: truncated ({len(data)} of {expected} bytes)")
    if len(data) > expected:
        raise FileFormatError(f"{name}: corrupt ({len(data) - expected} unexpected trailing bytes)")
    check = hashlib.sha256(data[: head_end - _DIGEST_LEN])
    check.update(bytes(_DIGEST_LEN))
    check.update(data[head_end:])
    if check.digest() != digest:
        raise FileFormatError(f"{name}: corrupt (checksum mismatch)")


def _decode_array(key: str, entry: object, name: str) -> np.ndarray:
    if not isinstance(entry, dict):
        raise FileFormatError(f"{name}: array {key!r} is malformed")
    dtype_str, shape, data = entry.get("dtype"), entry.get("shape"), entry.get("data")
    try:
        dtype = np.dtype(dtype_str) if isinstance(dtype_str, str) else None
    except TypeError:
        dtype = None
    if (
        dtype is None
        or dtype.kind not in _NUMERIC_KINDS
        or dtype.fields is not None
        or dtype.subdtype is not None
        or dtype.byteorder == ">"
    ):
        raise FileFormatError(f"{name}: array {key!r} has unsupported dtype {dtype_str!r}")
    if (
        not isinstance(shape, list)
        or len(shape) > _MAX_NDIM
        or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape)
    ):
        raise FileFormatError(f"{name}: array {key!r} has a bad shape {shape!r}")
    if not isinstance(data, bytes):
        raise FileFormatError(f"{name}: array {key!r} has no data")
    count = 1
    for n in shape:
        count *= n
    if count * dtype.itemsize != len(data):
        raise FileFormatError(
            f"{name}: array {key!r} holds {len(data)} bytes, "
            f"its shape {tuple(shape)} of {dtype.str} needs {count * dtype.itemsize}"
        )
    return np.frombuffer(data, dtype=dtype).reshape(tuple(shape))


def _check_schema(arrays: dict, schema: dict[str, tuple[str, int]], name: str) -> None:
    for key, (dtype_str, ndim) in schema.items():
        if key not in arrays:
            raise FileFormatError(f"{name}: missing array {key!r}")
        a = arrays[key]
        if a.dtype != np.dtype(dtype_str) or a.ndim != ndim:
            raise FileFormatError(
                f"{name}: array {key!r} is {a.dtype.str} with {a.ndim} dimensions, "
                f"expected {np.dtype(dtype_str).str} with {ndim}"
            )


def decode_document(
    data: bytes | memoryview,
    *,
    format: str,
    max_version: int,
    schema: dict[str, tuple[str, int]] | None = None,
    name: str = "<bytes>",
) -> Document:
    """Parse and verify file bytes; ``name`` labels error messages. See ``read_document``."""
    data = memoryview(data)
    if len(data) == 0:
        raise FileFormatError(f"{name}: empty file")
    header, head_end = _unpack_header(data, name)
    header = _check_header(header, name, format, max_version)
    _verify(data, head_end, header, name)
    payload = _unpack_payload(data[head_end:], name)
    if (
        not isinstance(payload, dict)
        or not isinstance(payload.get("arrays"), dict)
        or not isinstance(payload.get("meta"), dict)
    ):
        raise FileFormatError(f"{name}: corrupt payload (no arrays or meta)")
    arrays = {str(k): _decode_array(str(k), v, name) for k, v in payload["arrays"].items()}
    if schema is not None:
        _check_schema(arrays, schema, name)
    header = {k: v for k, v in header.items() if k not in _RESERVED}
    return Document(header=header, arrays=arrays, meta=payload["meta"])


#: Largest .cdtmap / .cdtinit accepted. Far above any real map's (a million-cell map is a few
#: hundred MB); it only stops a hostile or mistaken file from being read into memory whole.
MAX_FILE_BYTES = 2 << 30


@contextlib.contextmanager
def open_regular(path: str | Path, what: str) -> Iterator[tuple[int, os.stat_result]]:
    """A file descriptor and stat of a regular file, or a CdtError (without the path) saying
    why not. Opened non-blocking and checked on the descriptor: a FIFO does not hang the open,
    a device such as /dev/zero is refused before a byte is read, and no swap between a check
    and the open can slip one in."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise CdtError("no such file") from None
    except IsADirectoryError:
        raise CdtError(f"is a folder, not {what}") from None
    except OSError as exc:
        raise CdtError(f"cannot read ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise CdtError(f"is a folder, not {what}")
        if not stat.S_ISREG(st.st_mode):
            raise CdtError("not a regular file")
        yield fd, st
    except OSError as exc:
        raise CdtError(f"cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)


def read_bounded(path: str | Path, format: str, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, or a FileFormatError naming the
    file and saying why not (see ``open_regular``)."""
    try:
        with open_regular(path, f"a {format} file") as (fd, st):
            if st.st_size > limit:
                raise CdtError(f"{st.st_size:,} bytes is larger than any {format} file ({limit:,})")
            with open(fd, "rb", closefd=False) as f:
                return f.read(st.st_size)  # what it holds now; growing meanwhile is not read
    except CdtError as exc:
        raise FileFormatError(f"{path}: {exc}") from None


def read_document(
    path: str | Path,
    *,
    format: str,
    max_version: int,
    schema: dict[str, tuple[str, int]] | None = None,
) -> Document:
    """Read a cdt file, rejecting anything but an intact ``format`` file we can read.

    ``schema`` maps required array names to (dtype string, ndim). Every problem (missing,
    empty, not msgpack, wrong format, newer version, truncated, corrupt, bad arrays) raises
    FileFormatError with one line naming the file. The returned arrays are read-only.
    """
    data = read_bounded(path, format)
    return decode_document(
        data, format=format, max_version=max_version, schema=schema, name=str(path)
    )
