"""cdt's compiled kernels: the inner loops of every stage, compiled by Cython at install.

One extension module per concept, named after the pure-Python module that drives it
(``kernels.occupancy`` for ``occupancy``, ...). They take and fill numpy arrays through typed
memoryviews and hold no state; nothing here is compiled or cached at run time.
"""
