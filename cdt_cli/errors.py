"""Errors a user can act on. The CLI turns them into one line on stderr and exit code 2."""


class CdtError(Exception):
    """Bad input: a message naming the problem, meant for the user, never a traceback."""


class FileFormatError(CdtError):
    """A .cdtmap / .cdtinit file that is not ours, truncated, corrupt, too new, or mismatched."""


def finite_nonnegative(value: object, what: str) -> float:
    """``value`` as a float, or a CdtError naming ``what`` (tolerances, radii, distances)."""
    try:
        f = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise CdtError(f"{what} must be a number, got {value!r}") from None
    if not (f >= 0 and f != float("inf")):
        raise CdtError(f"{what} must be a finite number >= 0, got {value!r}")
    return f


#: Largest magnitude accepted for a coordinate, resolution or scale read from a file: squares
#: and products of such numbers stay finite and normal, so no geometry step overflows.
MAX_MAGNITUDE = 1e100


def bounded(value: float, what: str, *, positive: bool = False) -> float:
    """``value`` if its magnitude is in [1/MAX_MAGNITUDE, MAX_MAGNITUDE] (or it is 0 when not
    ``positive``), else a CdtError naming ``what``."""
    size = abs(value)
    if positive and not value > 0:
        raise CdtError(f"{what} must be positive, got {value!r}")
    if size > MAX_MAGNITUDE or (0 < size < 1 / MAX_MAGNITUDE):
        raise CdtError(f"{what} {value!r} is outside the supported range 1e-100..1e100")
    return value


def shown(name: object, limit: int = 120) -> str:
    """A file name or value for a message: long ones are cut in the middle, so that a
    5000-character path (or goal line) still gives a readable one-line message."""
    text = str(name)
    if len(text) <= limit:
        return text
    half = (limit - 5) // 2
    return f"{text[:half]}[...]{text[-half:]}"


def point_text(p) -> str:
    """A point for a message or legend: 12 significant digits, enough to tell two points a
    hundredth of a millimetre apart at UTM (5e6 m) or 1e-6 m apart in lon/lat."""
    return f"({p[0]:.12g}, {p[1]:.12g})"
