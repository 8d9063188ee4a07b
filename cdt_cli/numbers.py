"""One strict reading of numbers written as text: options, environment variables, goal, pair
and scenario lines, and the numbers of a map_server YAML.

Python's ``float`` and ``int`` accept far more than a person or a C++ tool writes: ``1_0``
(10), Arabic-Indic or full-width digits, surrounding whitespace, ``infinity``; and an integer
of thousands of digits costs quadratic time, then overflows a float. Here a number is plain
ASCII decimal, ``[+-]digits[.digits][e[+-]digits]``, with at most MAX_DIGITS digits: what
``strtod`` and a C++ stream read in full, and nothing else. Only the standard library here:
the command line imports this before any option is read.
"""

from __future__ import annotations

import math
import re

from cdt_cli.errors import CdtError, shown

#: Most digits (mantissa and exponent) a number may have: a double holds 17 significant
#: digits and its largest finite value has 309, so longer text is no measurement.
MAX_DIGITS = 308

_DECIMAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INTEGER = re.compile(r"[+-]?[0-9]+")


def problem(text: object, *, integer: bool = False) -> str | None:
    """What keeps ``text`` from being read as a number (``integer``: a whole one), or None."""
    pattern = _INTEGER if integer else _DECIMAL
    if not (isinstance(text, str) and pattern.fullmatch(text)):
        return f"is not a {'whole' if integer else 'finite'} decimal number"
    if sum(c.isdigit() for c in text) > MAX_DIGITS:
        return f"has more than {MAX_DIGITS} digits"
    if not integer and not math.isfinite(float(text)):
        return "is beyond the largest finite number"
    return None


def parse_float(text: object, what: str) -> float:
    """``text`` (a str) as a finite float, else a CdtError naming ``what``."""
    why = problem(text)
    if why:
        raise CdtError(f"{what}: {shown(text, 40)!r} {why}")
    return float(text)  # type: ignore[arg-type]


def parse_int(text: object, what: str) -> int:
    """``text`` (a str) as an int of at most MAX_DIGITS digits, else a CdtError naming ``what``."""
    why = problem(text, integer=True)
    if why:
        raise CdtError(f"{what}: {shown(text, 40)!r} {why}")
    return int(text)  # type: ignore[arg-type]


def is_number(text: str) -> bool:
    """Whether ``parse_float`` reads ``text`` (for telling a negative number from an option)."""
    return problem(text) is None
