"""How the console and the pages say things: counted nouns ("1 tower", "48 viewpoints"),
runs of towers ("tower T97", "towers T4-T5") and paths as the user named them."""

from __future__ import annotations

import os
from pathlib import Path


def count(n: int, noun: str, plural: str | None = None) -> str:
    """``n`` and ``noun`` in the singular for exactly one, else ``plural`` (default noun + "s").

    Only the last word of ``noun`` takes the plural: ``count(2, "mission item")`` is
    "2 mission items".
    """
    return f"{n} {noun if n == 1 else (plural or noun + 's')}"


def towers_span(first: str, last: str) -> str:
    """"tower T97" for one tower, "towers T4-T5" for a run of them."""
    return f"tower {first}" if first == last else f"towers {first}-{last}"


def display_path(path: str | os.PathLike, start: str | os.PathLike | None = None) -> str:
    """``path`` relative to ``start`` (default: the current folder) when it lies inside it,
    else absolute: the folder the user named, not a resolved or temporary one."""
    p = Path(os.path.abspath(path))
    base = Path(os.path.abspath(start if start is not None else os.getcwd()))
    try:
        return p.relative_to(base).as_posix() or "."
    except ValueError:
        return str(p)
