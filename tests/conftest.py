"""Hypothesis profiles for the whole suite.

* ``ci`` (the default, and what ``make test`` selects): ``derandomize=True``, so every run tries
  the same examples and a correct tree cannot fail at random; no example database.
* ``dev``: random examples and the example database kept -- a nightly-style search for new
  failures: ``pytest tests --hypothesis-profile=dev`` (500 examples for a test that does not
  set its own ``max_examples``).

Hypothesis prints the profile in use in the pytest header.  A test's own ``@settings``
(``max_examples``, ``deadline``) still applies on top of the profile.
"""

from __future__ import annotations

from hypothesis import HealthCheck, settings

settings.register_profile("ci", derandomize=True, database=None, deadline=None,
                          print_blob=True, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", derandomize=False, deadline=None, print_blob=True,
                          max_examples=500)
settings.load_profile("ci")


def pytest_report_header(config):
    """Name the Hypothesis profile in the header of every run (not only with -v)."""
    changed = settings.default.show_changed()
    return (f"hypothesis profile {settings.get_current_profile_name()!r} -> "
            f"{changed or 'defaults'}")
