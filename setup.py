"""Builds cdt's compiled kernels (the private ``_name.pyx`` beside each driving module) ahead of
time, at install.

Everything else about the package is declared in pyproject.toml; this file only lists the
Cython extensions, so that ``pip install .`` / ``pip install -e .`` compile them with the
machine's C compiler and nothing is compiled when cdt runs.
"""

from pathlib import Path

import numpy
from Cython.Build import cythonize
from setuptools import Extension, setup

DIRECTIVES = {
    "language_level": "3",
    "boundscheck": False,
    "wraparound": False,
    "initializedcheck": False,
    "nonecheck": False,
    "cdivision": True,
    "infer_types": True,
    "embedsignature": True,
}

extensions = [
    Extension(
        ".".join(path.with_suffix("").parts),
        [str(path)],
        # numpy's C API (arrays made without a Python call) for the kernels that cimport it
        include_dirs=[numpy.get_include()],
        define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
        # -ffp-contract=off: no fused multiply-adds, so every product is rounded as written and
        # the error bounds of the exact predicates hold (and results match across machines);
        # -fno-math-errno: sqrt is one instruction, with no branch to set errno (its results
        # are the same; nothing here reads errno).
        extra_compile_args=["-O3", "-g0", "-ffp-contract=off", "-fno-fast-math", "-fno-math-errno"],
    )
    for path in sorted(Path("cdt_cli").rglob("_*.pyx"))
]

setup(ext_modules=cythonize(extensions, compiler_directives=DIRECTIVES, quiet=True))
