"""Shared pytest fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture
def repo_root() -> Path:
    """The repository's top folder."""
    return REPO


@pytest.fixture
def data_dir() -> Path:
    """tests/data, where the fixture files live."""
    return DATA
