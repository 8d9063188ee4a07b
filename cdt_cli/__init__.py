"""cdt: globally optimal 2D paths from one start to every point (CDT-Dijkstra)."""

__version__ = "0.1.0"
