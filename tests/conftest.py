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


@pytest.fixture(params=["c", "python"])
def reply_path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run a link test with the upload's requests answered by the C replier, then by
    the pure-Python path (what a machine without a compiler uses)."""
    from gcs_planner.link import fastpath

    if request.param == "c" and fastpath.FASTREPLY_MISSING is not None:
        pytest.skip(fastpath.FASTREPLY_MISSING)
    monkeypatch.setattr(fastpath, "USE_C", request.param == "c")
    return request.param


# the real ArduCopter SITL (../shared/sitl) as the ``arducopter`` fixture factory
from arducopter_sitl import arducopter  # noqa: E402,F401
