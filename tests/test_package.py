"""The package as installed: its version is the metadata's, its licence is declared, and its
runtime dependencies are exactly the third-party libraries cdt_cli imports."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from cli_run import CDT

import cdt_cli

PACKAGE = Path(cdt_cli.__file__).resolve().parent
#: Imported only where an optional extra is installed: the extra that provides each.
OPTIONAL = {"distributed": "dask"}


def test_cdt_version_is_the_installed_metadata(tmp_path):
    want = metadata.version("cdt-cli")
    r = subprocess.run([*CDT, "--version"], capture_output=True, text=True, cwd=tmp_path)
    assert (r.returncode, r.stdout, r.stderr) == (0, f"cdt {want}\n", "")
    assert cdt_cli.__version__ == want


def test_licence_is_an_spdx_expression_with_its_file():
    meta = metadata.metadata("cdt-cli")
    assert meta["License-Expression"] == "MIT"
    assert "LICENSE" in meta.get_all("License-File")


#: A kernel's ``import x`` / ``cimport x`` / ``from x ...`` (the C-level ones filtered below).
PYX_IMPORT = re.compile(r"^\s*(?:c?import\s+(\w+)|from\s+(\w+)[\w.]*\s+c?import\b)", re.M)
C_LEVEL = {"cython", "libc", "libcpp", "cpython"}


def third_party_imports() -> set[str]:
    """Top-level names of every non-stdlib module cdt_cli's sources import."""
    names: set[str] = set()
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names.add(node.module.split(".")[0])
    for path in PACKAGE.rglob("*.pyx"):
        names.update(a or b for a, b in PYX_IMPORT.findall(path.read_text()))
    names -= C_LEVEL | {"cdt_cli", "__future__"}
    return {n for n in names if n not in sys.stdlib_module_names}


def requirement_name(req: str) -> str:
    return re.split(r"[\s<>=!~;\[(]", req, maxsplit=1)[0].lower().replace("_", "-")


def test_runtime_dependencies_are_what_cdt_cli_imports():
    providers = metadata.packages_distributions()
    imported = {}
    for name in third_party_imports():
        assert name in providers, f"cdt_cli imports {name}, which no installed distribution has"
        imported[name] = {d.lower().replace("_", "-") for d in providers[name]}
    required = {requirement_name(r) for r in metadata.requires("cdt-cli") if "extra ==" not in r}
    in_extra = {
        (requirement_name(r), re.search(r'extra == "(\w+)"', r).group(1))
        for r in metadata.requires("cdt-cli")
        if "extra ==" in r
    }
    needed = set()
    for name, dists in imported.items():
        if name in OPTIONAL:
            assert {(d, OPTIONAL[name]) for d in dists} & in_extra, name
        else:
            assert dists & required, f"cdt_cli imports {name} but does not depend on {dists}"
            needed |= dists & required
    assert required == needed, f"declared but never imported: {sorted(required - needed)}"
