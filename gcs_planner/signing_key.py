"""MAVLink 2 signing key files, shared by the ground station and the simulated vehicle."""

from __future__ import annotations

import os
from pathlib import Path


def read_signing_key(path: str | os.PathLike[str]) -> bytes:
    """The 32-byte secret in ``path``: 32 raw bytes, or 64 hex digits (whitespace ignored).

    Raises ValueError with a message naming the file and what was expected.
    """
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ValueError(f"{path}: cannot read signing key ({exc.strerror})") from exc
    if len(raw) == 32:
        return raw
    text = raw.decode("ascii", errors="replace").strip()
    if len(text) == 64:
        try:
            return bytes.fromhex(text)
        except ValueError:
            pass
    raise ValueError(f"{path}: signing key must be 32 raw bytes or 64 hex digits, got {len(raw)} bytes")
