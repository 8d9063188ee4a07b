"""The navigation mesh: the convex dissection of free space into cells joined by cutlines, the
topology graph that holds it, and exact point location over it.
"""
