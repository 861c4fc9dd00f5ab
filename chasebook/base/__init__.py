"""Layer 1, the foundations every other layer stands on; nothing here imports another layer.

``config``
    :class:`ChaseConfig`: every parameter, with the paper's values and the open choices, and
    the checks of a configuration (``check_config``).
``checks``
    the package's one validation module (type and value checks, ``Rule``) and the progress bar.
``detmath``
    exp, log, cos and sin of turns, Box-Muller normals and annealing powers from IEEE-754 basic
    operations only: the same bits on every machine.
``backends``
    the one choice between the compiled kernels and the NumPy reference
    (``search_backend``, ``step_backend``).
``provenance``
    the machine record and the provenance file beside each committed artefact.
``version``
    the version string, in one place.
"""
