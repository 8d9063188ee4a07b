"""ROS map_server maps: a YAML naming an image, its resolution and origin, and thresholds."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import yaml

from cdt_cli.errors import MAX_MAGNITUDE, CdtError, bounded, shown
from cdt_cli.geometry.frame import Frame
from cdt_cli.geometry.occupancy import MODES, check_options
from cdt_cli.io.readers import DEFAULT_MAX_PIXELS, Source, read_file
from cdt_cli.io.readers.image import blocked_mask, decode_image
from cdt_cli.numbers import parse_float

REQUIRED = ("image", "resolution", "origin")


class _MapLoader(yaml.SafeLoader):
    """PyYAML's safe loader without its YAML 1.1 number spellings: every number stays the text
    it was written as, for ``_number`` to read as map_server does (yaml-cpp reads a double with
    a C++ stream: plain decimal only, so not 0x10 = 16, 1:30 = 90, 1_0 = 10 or .inf)."""


_MapLoader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if not tag.endswith((":int", ":float"))]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}


def _number(doc: dict, key: str) -> float:
    """A finite number written in plain decimal (``cdt_cli.numbers``), as map_server reads it."""
    v = doc[key]
    if not isinstance(v, str):
        raise CdtError(f"'{key}' must be a number, got {shown(repr(v), 60)}")
    return parse_float(v, f"'{key}'")


def _origin(doc: dict) -> tuple[float, float]:
    """origin: [x, y, yaw]; yaw is ignored, as map_server users expect."""
    v = doc["origin"]
    if not isinstance(v, list) or len(v) not in (2, 3):
        raise CdtError(f"'origin' must be [x, y, yaw], got {v!r}")
    xs = [bounded(_number({"origin": x}, "origin"), "'origin'") for x in v]
    return xs[0], xs[1]


#: Smallest pixel size relative to the map's coordinates: below it, neighbouring pixel corners
#: would be fewer than ~5000 float steps apart and the world frame could not keep them apart.
MIN_RELATIVE_RESOLUTION = 1e-12


def check_world_extent(origin: tuple[float, float], resolution: float, shape: tuple) -> None:
    """The world frame of an image of ``shape`` must be representable, pixel by pixel."""
    reach = max(abs(origin[0]), abs(origin[1])) + resolution * max(shape[0], shape[1])
    if reach > MAX_MAGNITUDE:
        raise CdtError(f"the map reaches {reach:.3g} in world units, beyond {MAX_MAGNITUDE:g}")
    if resolution < MIN_RELATIVE_RESOLUTION * reach:
        raise CdtError(
            f"'resolution' {resolution!r} is too fine for coordinates of {reach:.3g}: "
            "pixels would be below floating-point precision"
        )


def world_frame(origin: tuple[float, float], resolution: float, shape: tuple) -> Frame:
    """map_server's world frame of an image of ``shape`` (rows first), refused when it is not
    representable pixel by pixel: the one rule for YAML maps and arrays given a world frame."""
    ox, oy = (bounded(float(v), "'origin'") for v in origin)
    resolution = bounded(float(resolution), "'resolution'", positive=True)
    check_world_extent((ox, oy), resolution, shape)
    return Frame.ros_world(ox, oy, resolution, shape[0])


def _negate(doc: dict) -> bool:
    v = doc["negate"]
    if isinstance(v, bool) or v in ("0", "1"):
        return v in (True, "1")
    raise CdtError(f"'negate' must be 0, 1, true or false, got {v!r}")


def parse_map_yaml(data: bytes, overrides: dict[str, Any]) -> dict[str, Any]:
    """The YAML's settings, with the given (non-None) options replacing its values."""
    try:
        doc = yaml.load(data, Loader=_MapLoader)  # noqa: S506 (a safe loader)
    except yaml.YAMLError as e:
        where = getattr(e, "problem_mark", None)
        at = f" at line {where.line + 1}" if where is not None else ""
        raise CdtError(f"not a valid YAML file{at}") from None
    except RecursionError:
        raise CdtError("not a map_server YAML (nested too deeply)") from None
    if not isinstance(doc, dict):
        raise CdtError("not a map_server YAML (expected keys image, resolution, origin, ...)")
    needed = REQUIRED + tuple(k for k, v in overrides.items() if v is None)
    missing = [k for k in needed if k not in doc]
    if missing:
        raise CdtError(f"missing key {', '.join(repr(k) for k in missing)}")
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise CdtError(f"'image' must be a file name, got {image!r}")
    resolution = bounded(_number(doc, "resolution"), "'resolution'", positive=True)
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise CdtError(f"'mode' must be one of {', '.join(MODES)}, got {mode!r}")
    out = {"image": image.strip(), "resolution": resolution, "origin": _origin(doc), "mode": mode}
    for key in ("occupied_thresh", "free_thresh"):
        out[key] = _number(doc, key) if overrides[key] is None else overrides[key]
    out["negate"] = _negate(doc) if overrides["negate"] is None else bool(overrides["negate"])
    return out


def _exists(path: Path) -> bool:
    """Whether ``path`` exists; a name the system cannot even look up (too long) does not."""
    try:
        return path.exists()
    except OSError:
        return False


def read_ros_yaml(
    path: Path,
    data: bytes,
    *,
    occupied_thresh: float | None,
    free_thresh: float | None,
    negate: bool | None,
    unknown: str,
    frame: str | None,
    max_pixels: int = DEFAULT_MAX_PIXELS,
) -> Source:
    cfg = parse_map_yaml(
        data,
        {"occupied_thresh": occupied_thresh, "free_thresh": free_thresh, "negate": negate},
    )
    check_options(cfg["occupied_thresh"], cfg["free_thresh"], cfg["mode"], unknown)
    if frame not in (None, "world", "pixel"):
        raise CdtError(f"frame {frame!r} is not available for a ROS map (world or pixel)")
    image_path = Path(cfg["image"])
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    if not _exists(image_path):
        beside = path.parent / image_path.name
        hint = (
            f" (a file '{shown(beside)}' exists: fix the YAML's image path)"
            if _exists(beside)
            else ""
        )
        raise CdtError(f"image '{shown(image_path)}' does not exist{hint}")
    try:
        image_bytes = read_file(image_path, max_pixels)
        image = decode_image(image_bytes, max_pixels)
    except CdtError as e:
        raise CdtError(f"image '{shown(image_path)}': {e}") from None
    if frame == "pixel":
        fr = Frame.identity("pixel")
    else:
        fr = world_frame(cfg["origin"], cfg["resolution"], image.shape)
    params = {k: cfg[k] for k in ("occupied_thresh", "free_thresh", "negate", "mode")}
    params["unknown"] = unknown
    blocked = blocked_mask(image, **params)
    digest = hashlib.sha256(data)
    digest.update(image_bytes)
    return Source(
        occupied=blocked,
        free_space=None,
        frame=fr,
        sha256=digest.hexdigest(),
        params={**params, "frame": fr.name},
        path=str(path),
        kind="ros",
    )
