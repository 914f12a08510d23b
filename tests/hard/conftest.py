"""Every test under tests/hard is part of the stress suite (``pytest -m hard``)."""

import pytest


def pytest_collection_modifyitems(items):
    for item in items:
        if "/hard/" in str(item.fspath).replace("\\", "/"):
            item.add_marker(pytest.mark.hard)
