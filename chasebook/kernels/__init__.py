"""Layer 3, the compiled twins (numba): each kernel is the twin of a readable NumPy function of a
lower layer, and tests hold the two together bit for bit.

``jitmath`` is the compiled twin of :mod:`chasebook.base.detmath` (and the summation order and
dot products the kernels share); ``search`` of the NGnet mesh search, ``world`` of the world
step, ``update`` of the Q-learning update.  This ``__init__`` imports none of them: importing a
kernel compiles or loads it, which only the backend that runs it should pay for.
"""
