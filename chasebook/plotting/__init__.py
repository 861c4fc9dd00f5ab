"""Plotting: one function per figure of the paper and of the book.

Every function takes plain data (arrays, dataclasses from :mod:`chasebook.experiments`) or
package objects and returns a :class:`matplotlib.figure.Figure` (or an animation); none of them
computes a result.  matplotlib is imported here, never by the numerical core.
"""

from chasebook.plotting._chase import *  # noqa: F401,F403
from chasebook.plotting._learning import *  # noqa: F401,F403
from chasebook.plotting._ngnet import *  # noqa: F401,F403
from chasebook.plotting._qfunction import *  # noqa: F401,F403
from chasebook.plotting._search import *  # noqa: F401,F403
from chasebook.plotting._sweep import *  # noqa: F401,F403
from chasebook.plotting._tabular import *  # noqa: F401,F403

from chasebook.plotting import (_chase, _learning, _ngnet, _qfunction,  # noqa: E402
                                _search, _sweep, _tabular)

__all__ = [name for module in (_chase, _learning, _ngnet, _qfunction, _search, _sweep, _tabular)
           for name in module.__all__]
