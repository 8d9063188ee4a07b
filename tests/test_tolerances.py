"""No new tolerance: every small float constant of the core packages (geometry, mesh,
planning and the top-level modules: where geometric decisions are made; io and cli only
read, write and print) is a named constant of ``cdt_cli/geometry/tolerances.py``, documented
in docs/conventions.md. A literal such as ``1e-12`` anywhere else in their code (comments and
strings aside) fails here."""

from __future__ import annotations

import io
import tokenize
from pathlib import Path

import pytest

from cdt_cli.geometry import tolerances

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "cdt_cli"
CORE = [*(PACKAGE / d for d in ("geometry", "mesh", "planning")), PACKAGE]
SMALL = 1e-3  # a float literal below this is a tolerance (or an exact constant to be named)


def sources() -> list[Path]:
    files = {p for d in CORE[:-1] for ext in ("py", "pyx", "pxd") for p in d.rglob(f"*.{ext}")}
    files |= set(PACKAGE.glob("*.py"))
    return sorted(files - {PACKAGE / "geometry" / "tolerances.py"})


def small_literals(text: str) -> list[tuple[int, str]]:
    """(line, literal) of every float literal below SMALL in code (not comments or strings)."""
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type != tokenize.NUMBER or not any(c in tok.string.lower() for c in ".e"):
            continue
        if tok.string.lower().startswith("0x") or tok.string.lower().endswith("j"):
            continue
        value = float(tok.string.replace("_", ""))
        if 0.0 < value < SMALL:
            out.append((tok.start[0], tok.string))
    return out


def test_the_scan_catches_a_literal_tolerance() -> None:
    code = "if abs(x) < 1e-12 * scale:  # 1e-9 in a comment is fine\n    y = '1e-6'\n"
    assert small_literals(code) == [(1, "1e-12")]
    assert small_literals("cdef double tol = 0.000001\n") == [(1, "0.000001")]


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_literal_tolerance_in_the_core(path: Path) -> None:
    found = small_literals(path.read_text())
    assert not found, (
        f"{path.relative_to(ROOT)}: literal tolerance(s) {found}; name them in "
        "cdt_cli/geometry/tolerances.py and document them in docs/conventions.md"
    )


def test_every_tolerance_is_named_positive_and_documented() -> None:
    doc = (ROOT / "docs" / "conventions.md").read_text()
    assert len(tolerances.ALL) >= 10
    for name, value in tolerances.ALL.items():
        assert isinstance(value, float) and 0.0 < value < SMALL, name
        assert f"`{name}`" in doc, f"{name} is not listed in docs/conventions.md"


def test_the_kernels_inlined_clamp_is_the_named_one():
    """``_getgoal.pxd`` inlines CLAMP as a C constant: it must be 1 + CLAMP_PENALTY."""
    from cdt_cli.planning._getgoal import CLAMP_FACTOR

    assert CLAMP_FACTOR == 1.0 + tolerances.CLAMP_PENALTY


def test_the_kernels_inlined_near_parallel_is_the_named_one():
    from cdt_cli.planning._getgoal import NEAR_PARALLEL_SIN2

    assert NEAR_PARALLEL_SIN2 == tolerances.NEAR_PARALLEL


def test_the_kernels_inlined_shadow_band_is_the_named_one():
    from cdt_cli.planning._getgoal import SHADOW_BAND_FRACTION

    assert SHADOW_BAND_FRACTION == tolerances.SHADOW_BAND


def test_the_kernels_inlined_turn_sin_is_the_named_one():
    from cdt_cli.planning._getgoal import TURN_SIN_BOUND

    assert TURN_SIN_BOUND == tolerances.TURN_SIN
