"""Plotting: one function per figure of the paper and of the book.

Every figure fits the book's text column at 100 dpi (at most :data:`COLUMN_WIDTH` inches wide)
and no text in it is smaller than :data:`MIN_FONT_SIZE` points.

Every function takes plain data (arrays, dataclasses from :mod:`chasebook.study.experiments`) or
package objects and returns a :class:`matplotlib.figure.Figure` (or an animation); none of them
computes a result.  matplotlib is imported here, never by the numerical core.
"""

from chasebook.plotting import (_chase, _learning, _ngnet, _qfunction, _search,  # noqa: E402
                                _study, _sweep, _tabular)
from chasebook.plotting._chase import *  # noqa: F401,F403
from chasebook.plotting._learning import *  # noqa: F401,F403
from chasebook.plotting._ngnet import *  # noqa: F401,F403
from chasebook.plotting._qfunction import *  # noqa: F401,F403
from chasebook.plotting._search import *  # noqa: F401,F403
from chasebook.plotting._study import *  # noqa: F401,F403
from chasebook.plotting._sweep import *  # noqa: F401,F403
from chasebook.plotting._tabular import *  # noqa: F401,F403

__all__ = [name for module in (_chase, _learning, _ngnet, _qfunction, _search, _study, _sweep,
                               _tabular)
           for name in module.__all__]

from chasebook.plotting._common import (COLUMN_WIDTH, FRAME_WIDTH,  # noqa: E402,F401
                                        MIN_FONT_SIZE, smallest_font_size)

__all__ += ["COLUMN_WIDTH", "FRAME_WIDTH", "MIN_FONT_SIZE", "smallest_font_size"]
