"""Test-suite settings: CI runs the property tests derandomized (the same examples every run,
so a red CI is reproducible); a developer's run explores new examples each time."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
