"""Layer 2, the chase task of §3.1-3.2, independent of any learner.

``chase``
    the rules as pure vectorised functions: torus geometry (``minimal_image``,
    ``observations``, ``distances``), moves, the prey's step, rewards, and the whole step of
    many episodes (``step_positions``).
``actions``
    the actions the task accepts (``validate_actions``, ``legal_action``): never clipped.
``env``
    :class:`ChaseEnv`, the rules played one step at a time (PettingZoo's parallel conventions).
``situations``
    the geometry of Fig. 6 (``SITUATIONS``, ``A_OFFSET``, ``PAPER_DIRECTIONS``).
``grid_pursuit``
    the discrete pursuit grid of chapter 2 (:class:`GridPursuit`).
``baselines``
    the random and heuristic chasers (``random_policy``, ``heuristic_policy``).
"""
