"""cdt: globally optimal 2D paths from one start to every point (CDT-Dijkstra).

import cdt_cli
m = cdt_cli.build_map("maps/cluttered.png")
init = m.set_init((100, 100))
init.get_goal((900, 900)).path
"""

__version__ = "0.1.0"

from cdt_cli.api import GoalResult, Init, Map, build_map, load_init, load_map  # noqa: E402
from cdt_cli.errors import CdtError, FileFormatError  # noqa: E402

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
