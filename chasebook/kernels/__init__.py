"""Layer 3, the compiled twins (numba): each kernel is the twin of a readable NumPy function of a
lower layer, and tests hold the two together bit for bit.

``jitmath``
    the compiled twin of :mod:`chasebook.base.detmath`, NumPy's pairwise summation order and
    the fixed-lane dot products the kernels share.
``search``
    the NGnet mesh search (``ngnet_mesh_search_numba``).
``world``
    the world step (``step_positions``, and the engine's ``engine_move``, ``engine_finish``).
``update``
    the Q-learning update (``q_update``, ``engine_update``).

This ``__init__`` imports none of them: importing a kernel compiles or loads it, which only the
backend that runs it should pay for.
"""
