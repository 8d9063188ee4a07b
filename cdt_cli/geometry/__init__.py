"""Geometry: exact predicates, coordinate frames, occupancy, conservative polygons and their
simplification. Pure: no files, no CLI.
"""
