"""Layer 5, trials.

``training``
    :func:`train`, one trial read top to bottom (the book's listing and the tests' oracle),
    and :class:`TrainResult`.
``engine``
    :func:`train_batch`: many trials at once, bit for bit ``train``; the one production loop.
``evaluation``
    greedy chasers and baselines on shared evaluation episodes (``evaluate``,
    ``evaluate_policy``, :class:`EvalResult`).
``io``
    saving and loading agents and results (``save_agents``, ``load_agents``, ``save_result``,
    ``load_result``).
"""
