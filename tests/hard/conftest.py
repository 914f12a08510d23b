"""Every test under tests/hard is part of the stress suite (``pytest -m hard``).

Under CI the property-based tests replay a fixed set of examples (reproducible
landings); elsewhere hypothesis explores new ones on every run.
"""

import os

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


def pytest_collection_modifyitems(items):
    for item in items:
        if "/hard/" in str(item.fspath).replace("\\", "/"):
            item.add_marker(pytest.mark.hard)
