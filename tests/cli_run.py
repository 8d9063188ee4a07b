"""Run the ``cdt`` command in-process and capture its exit code and output; ``CDT``, the
installed command, for the tests that need a process of their own."""

from __future__ import annotations

import io
import sys
from pathlib import Path

from cdt_cli.cli import main

#: The installed ``cdt``: the console script beside this interpreter. Not ``python -m cdt_cli``,
#: which would import the package from the working directory when that is the source tree.
CDT = [str(Path(sys.executable).with_name("cdt"))]


def run_cli(*args: str, stdin: str = "") -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``cdt args...``."""
    old = sys.argv, sys.stdin, sys.stdout, sys.stderr
    out, err = io.StringIO(), io.StringIO()
    sys.argv = ["cdt", *map(str, args)]
    sys.stdin, sys.stdout, sys.stderr = io.StringIO(stdin), out, err
    code = 0
    try:
        main()
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    finally:
        sys.argv, sys.stdin, sys.stdout, sys.stderr = old
    return code, out.getvalue(), err.getvalue()


def error_line(code: int, err: str) -> str:
    """The ``cdt: error:`` line of a refused run: exit 2, no traceback, one error line, after
    the command's usage line for a usage error (as click prints it)."""
    lines = err.strip().splitlines()
    assert code == 2, err
    assert "Traceback" not in err and "\u2500" not in err and "\u256d" not in err, err
    assert lines and lines[-1].startswith("cdt: error:"), err
    assert len(lines) == 1 or (len(lines) == 2 and lines[0].startswith("Usage: cdt ")), err
    return lines[-1]
