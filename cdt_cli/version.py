"""cdt's version, read from the installed distribution's metadata: pyproject.toml is its one
source. Read on first use only, since ``importlib.metadata`` costs a query milliseconds."""

from __future__ import annotations

import functools

DISTRIBUTION = "cdt-cli"


@functools.cache
def version() -> str:
    """The installed version ("0+unknown" for a source tree put on the path uninstalled)."""
    from importlib import metadata

    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return "0+unknown"
