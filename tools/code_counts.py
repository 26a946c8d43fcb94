#!/usr/bin/env python3
"""Counts the issue-27 code-structure targets are measured by (AST walks, no imports).

- ``pytest.raises`` calls in tests/*.py and how many give ``match=`` (message text);
- gcs_planner names starting with ``_`` that tests import or reach as attributes (not
  ``self._x``, not ``sys`` / ``os``);
- the classes of gcs_planner with the most methods.

``python tools/code_counts.py [-v]`` (``-v`` lists the private names).
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def raises_counts(tests: Path) -> tuple[int, int]:
    """(pytest.raises calls, those with match=) in ``tests``/*.py."""
    total = match = 0
    for f in sorted(tests.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "raises"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "pytest"):
                total += 1
                match += any(k.arg == "match" for k in node.keywords)
    return total, match


def private_names(tests: Path) -> tuple[list[str], list[str]]:
    """(private gcs_planner names imported, private attributes reached) by ``tests``/*.py."""
    imported, reached = [], []
    for f in sorted(tests.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("gcs_planner"):
                imported += [f"{f.name}: {node.module}.{a.name}" for a in node.names
                             if a.name.startswith("_") and not a.name.startswith("__")]
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
                base = node.value
                if isinstance(base, ast.Name) and base.id in ("self", "sys", "os"):
                    continue
                reached.append(f"{f.name}: {ast.unparse(node)}")
    return imported, reached


def largest_classes(package: Path, n: int = 3) -> list[tuple[int, str]]:
    """The ``n`` classes of ``package`` with the most methods: (methods, file:class)."""
    rows = []
    for f in package.rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ClassDef):
                methods = sum(isinstance(b, (ast.FunctionDef, ast.AsyncFunctionDef)) for b in node.body)
                rows.append((methods, f"{f.relative_to(package.parent)}:{node.name}"))
    return sorted(rows, reverse=True)[:n]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-v", action="store_true", help="list the private names")
    args = ap.parse_args(argv)
    total, match = raises_counts(REPO / "tests")
    imported, reached = private_names(REPO / "tests")
    print(f"pytest.raises: {total}, with match=: {match}")
    print(f"private gcs_planner names: {len(imported)} imported, {len(reached)} attributes reached")
    if args.v:
        print("\n".join(["  " + x for x in imported + reached]))
    for methods, name in largest_classes(REPO / "gcs_planner"):
        print(f"{methods:3d} methods  {name}")


if __name__ == "__main__":
    main()
