"""The Hypothesis profile follows the CI environment variable (tests/conftest.py)."""

import os

from hypothesis import settings


def test_profile_follows_ci_variable():
    ci = bool(os.environ.get("CI"))
    assert settings.get_current_profile_name() == ("ci" if ci else "dev")
    assert settings.default.derandomize is ci
    assert settings.default.print_blob is True
