"""Atomic file writes: a temporary file in the target's folder, then os.replace."""

from __future__ import annotations

import os
from pathlib import Path

from gcs_planner.errors import MissionError
from gcs_planner.fileio import write_atomic


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` so that readers see the old file or the new one.

    Raises MissionError naming the file when the folder cannot be written.
    """
    target = Path(path)
    try:
        return write_atomic(target, text, fsync=True)
    except OSError as exc:
        raise MissionError(f"{target}: cannot write: {exc.strerror or exc}") from exc
