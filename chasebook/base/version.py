"""The package version, in one place (read by ``chasebook.__version__``, the file formats of
:mod:`chasebook.learning.io` and the result cache)."""

__version__ = "0.1.0"
