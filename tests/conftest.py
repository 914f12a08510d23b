"""Shared fixtures: paths to the repository's example scenes."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def clamped_case() -> Path:
    """The clamped circular plate scene of the paper's section 5 (one Table 1 case)."""
    path = REPO / "cases" / "clamped_circular_plate.toml"
    assert path.is_file(), path
    return path
