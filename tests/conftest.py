"""Shared test configuration.

Hypothesis profiles: ``ci`` (selected when the environment variable ``CI`` is set) draws the same examples on every
run (``derandomize=True``), so a CI failure reproduces locally with ``CI=1 pytest ...``, and prints the blob that
replays a failing example; ``dev`` (otherwise) keeps Hypothesis's random exploration and its example database.
Select another explicitly with ``pytest --hypothesis-profile=NAME``.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings
from rerun_sink import sink  # noqa: F401 - a fixture for the live-viewing tests

settings.register_profile("ci", derandomize=True, print_blob=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", print_blob=True)
settings.load_profile("ci" if os.environ.get("CI") else "dev")
