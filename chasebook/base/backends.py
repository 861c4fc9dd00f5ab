"""Which implementation runs the three hot paths: the compiled kernels or the NumPy reference.

numba is a dependency of chasebook: by default the mesh search of §3.3
(:mod:`chasebook.kernels.search`), the world step of §3.1-3.2 (:mod:`chasebook.kernels.world`)
and the Q-learning update of eq. 1 and eqs. 5-8 (:mod:`chasebook.kernels.update`) run compiled.
The NumPy functions (:func:`chasebook.learner.argmax.ngnet_mesh_search_numpy`,
:func:`chasebook.task.chase.step_positions`, :func:`chasebook.model.ngnet.sgd_step`) are the
readable reference the kernels are tested against; they are selected explicitly:

* ``CHASEBOOK_SEARCH_BACKEND=numpy`` -- everything in NumPy (the step follows the search);
* ``CHASEBOOK_STEP_BACKEND=numpy`` -- the world step and the update in NumPy, the search
  compiled.

The compiled world step is bitwise the reference's; the compiled search and update agree with
theirs to about 1e-13 and 1e-15 relative (tested), not bitwise, so the same seed gives the same
run only with the same backends.  Either backend gives the same bits on every machine: both
evaluate every elementary function with :mod:`chasebook.base.detmath` (or its compiled twin) and
sum in an order the code fixes.
"""

from __future__ import annotations

import os

__all__ = ["BACKENDS", "SEARCH_VARIABLE", "STEP_VARIABLE", "search_backend", "step_backend",
           "check_backend"]

BACKENDS = ("numba", "numpy")
"""the two implementations of each hot path"""

SEARCH_VARIABLE = "CHASEBOOK_SEARCH_BACKEND"
"""environment variable that selects the backend of the search (and, unless the step's own
variable is set, of the step)"""

STEP_VARIABLE = "CHASEBOOK_STEP_BACKEND"
"""environment variable that selects the backend of the world step and of the update"""


def _wanted(variable: str) -> str:
    value = os.environ.get(variable, "")
    if value not in ("",) + BACKENDS:
        raise ValueError(f"{variable} must be 'numba' or 'numpy', got {value!r}")
    return value


def search_backend() -> str:
    """The backend of :func:`chasebook.learner.argmax.ngnet_mesh_search`: ``"numba"`` unless
    ``CHASEBOOK_SEARCH_BACKEND=numpy``."""
    return _wanted(SEARCH_VARIABLE) or "numba"


def step_backend() -> str:
    """The backend of the world step and of the Q-learning update: that of the search unless
    ``CHASEBOOK_STEP_BACKEND`` says otherwise (``numba`` there needs the numba search)."""
    wanted = _wanted(STEP_VARIABLE)
    search = search_backend()
    if wanted == "numba" and search != "numba":
        raise ValueError(f"{STEP_VARIABLE}=numba needs the numba search backend "
                         f"({SEARCH_VARIABLE} not 'numpy')")
    return wanted or search


def check_backend(backend: str | None, default) -> str:
    """``backend`` if it names one of :data:`BACKENDS`, ``default()`` if it is None."""
    if backend is None:
        return default()
    if backend not in BACKENDS:
        raise ValueError(f"backend must be 'numpy', 'numba' or None, got {backend!r}")
    return backend
