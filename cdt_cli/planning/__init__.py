"""Planning over the mesh: SetInit (encoding sets of every cutline), GetGoal (the optimal path to
any goal), the exact distance field, homotopy classes and many (start, goal) pairs.
"""
