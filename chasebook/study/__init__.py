"""Layer 6, the studies.

``experiments``
    the paper's studies, one function per figure (Figs. 3-7).
``diagnostics``
    why a trial learns: greedy direction error and step size per snapshot.
``cache``
    a store of trained ablations on disk, shared by the chapters.
``sweep``
    grids of configurations x seeds: a resumable store, any executor, the tidy table
    (a package: ``grid``, ``measures``, ``store``, ``runner``, ``table``).
``annealing``
    the annealing study over the committed tables (``python -m chasebook.study.annealing``).
``verdicts``
    the verdict on each claim of the paper, by the book's criteria.
``stats``
    intervals, exact sign-flip tests, Holm within named families, stability measures.
``cooperation``
    coordination a capture does not force, against independent pursuers and the heuristic.
``fig7``
    Fig. 7 against pure pursuit and the heuristic's directions.
``drl``
    what deep RL makes of the chase (``python -m chasebook.study.drl``; extra ``[drl]``).
``verify``
    ``chasebook verify``: committed trials regenerated here, compared byte for byte.

Each is imported as its module (``from chasebook.study import sweep``); this ``__init__``
imports none of them, since ``drl`` needs the ``[drl]`` extra and ``sweep`` pandas.
"""
