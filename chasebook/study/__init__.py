"""Layer 6, the studies: the paper's experiments (Figs. 3-7), diagnostics, the cache of trained
ablations, sweeps of configurations x seeds, the annealing study over the committed tables,
the statistics under the verdicts, coordination, Fig. 7 against its baselines, deep RL on the
chase, and ``chasebook verify``.

Each is imported as its module (``from chasebook.study import sweep``); this ``__init__``
imports none of them, since ``drl`` needs the ``[drl]`` extra and ``sweep`` pandas.
"""
