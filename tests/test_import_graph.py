"""cdt_cli's import graph, read from the source (every import statement, the ones inside
functions included): it has no cycle, and the query path imports none of the libraries that
only building a map needs.

Query latency is mostly import time, so ``cdt get-goal`` and ``cdt set-init`` (and
``cdt_cli.load_init(...).get_goal`` from Python) must not pull in OpenCV, Shapely or pyproj.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import cdt_cli

PACKAGE = Path(cdt_cli.__file__).resolve().parent
#: Loaded only to build, render or export a map (and typer's optional extras).
BUILD_ONLY = ("cv2", "shapely", "pyproj", "numba", "pydantic", "rich", "scipy")
#: ``cimport``/``import`` of a cdt_cli module in a compiled kernel.
PYX_IMPORT = re.compile(
    r"^\s*(?:from\s+(cdt_cli[\w.]*)\s+c?import|c?import\s+(cdt_cli[\w.]*))", re.M
)


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    found = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    found.update({module_name(p): p for p in PACKAGE.rglob("*.pyx")})
    return found


def imported(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The cdt_cli modules ``name`` imports: ``from a import b`` names module ``a.b`` when that
    is a module, else ``a``."""
    is_package = path.name == "__init__.py"
    targets: set[str] = set()
    if path.suffix == ".pyx":
        for m in PYX_IMPORT.finditer(path.read_text()):
            targets.add(m.group(1) or m.group(2))
        return {t for t in targets if t in known}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = name if is_package else name.rpartition(".")[0]
                for _ in range(node.level - 1):
                    package = package.rpartition(".")[0]
                base = f"{package}.{base}".rstrip(".")
            for a in node.names:
                sub = f"{base}.{a.name}"
                targets.add(sub if sub in known else base)
    return {t for t in targets if t in known and t != name}


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imported(name, path, known) for name, path in known.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """One cycle through each strongly connected component of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_the_graph_is_read_whole():
    """The reader finds the edges it must (so an empty graph cannot pass the cycle test)."""
    edges = graph()
    assert "cdt_cli.api" in edges["cdt_cli"]
    assert "cdt_cli.planning._getgoal" in edges["cdt_cli.planning.getgoal"]
    # an import inside a function: get-goal loads the library only once its options are read
    assert "cdt_cli.api" in edges["cdt_cli.cli.get_goal"], "imports inside functions are read"


def test_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle():
    assert cycles(graph()) == []


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("query")
    grid = np.zeros((40, 60), bool)
    grid[10:25, 15:22] = True
    m = cdt_cli.build_map(grid)
    m.save(d / "m.cdtmap")
    m.set_init((5, 17)).save(d / "m.cdtinit")
    return d


def loaded_by(files: Path, code: str) -> list[str]:
    """The BUILD_ONLY libraries in sys.modules after ``code`` ran in a fresh interpreter."""
    probe = f"import sys\n{code}\nprint(sorted(m for m in {BUILD_ONLY!r} if m in sys.modules))\n"
    r = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, cwd=files, timeout=120
    )
    assert r.returncode == 0, r.stderr
    return eval(r.stdout.strip().splitlines()[-1])


def run_main(*argv: str) -> str:
    return (
        f"sys.argv = ['cdt', *{list(argv)!r}]\n"
        "from cdt_cli.cli import main\n"
        "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
    )


@pytest.mark.parametrize(
    "argv",
    [
        ("get-goal", "m.cdtinit", "--goal", "50", "30"),
        ("get-goal", "m.cdtinit", "--goal", "50", "30", "--format", "csv", "--snap"),
        ("set-init", "m.cdtmap", "--start", "5", "17", "-o", "again.cdtinit", "-q"),
    ],
    ids=lambda a: " ".join(a[:1] + a[5:]),
)
def test_the_query_commands_import_no_build_library(files, argv):
    assert loaded_by(files, run_main(*argv)) == []


def test_load_init_get_goal_imports_no_build_library(files):
    code = "import cdt_cli\nprint(cdt_cli.load_init('m.cdtinit').get_goal((50, 30)).length)"
    assert loaded_by(files, code) == []
