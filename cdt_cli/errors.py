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
