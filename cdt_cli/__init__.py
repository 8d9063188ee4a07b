"""cdt: globally optimal 2D paths from one start to every point (CDT-Dijkstra).

import cdt_cli
m = cdt_cli.build_map("maps/cluttered.png")
init = m.set_init((100, 100))
init.get_goal((900, 900)).path
"""

from cdt_cli.api import GoalResult, Init, Map, build_map, load_init, load_map
from cdt_cli.errors import CdtError, FileFormatError


def __getattr__(name: str) -> str:
    """``cdt_cli.__version__``, from the installed metadata (cdt_cli/version.py)."""
    if name == "__version__":
        from cdt_cli.version import version

        return version()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CdtError",
    "FileFormatError",
    "GoalResult",
    "Init",
    "Map",
    "build_map",
    "load_init",
    "load_map",
]
