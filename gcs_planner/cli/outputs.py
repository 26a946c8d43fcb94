"""Every command creates the folder it is told to write into (issue 17)."""

from __future__ import annotations

import os
from pathlib import Path

from gcs_planner.errors import ConfigError


def make_folder(folder: str | os.PathLike, option: str) -> Path:
    """Create ``folder`` (and its parents) if missing; ConfigError naming ``option`` if it cannot be."""
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(None, option, f"cannot create the folder {path}: {exc.strerror or exc}") from None
    return path


def parent_folder(file: str | os.PathLike, option: str) -> Path:
    """Create the folder ``file`` will be written into; ``file`` as a Path."""
    make_folder(Path(os.path.abspath(file)).parent, option)
    return Path(file)
