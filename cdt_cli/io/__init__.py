"""Files in and out: map readers (``readers``), cdt's own containers (``.cdtmap``, ``.cdtinit``),
GeoJSON export and rendered pictures.
"""
