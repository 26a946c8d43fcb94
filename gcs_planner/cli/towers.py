"""``gcs-planner towers``: list the tower library's types with their main dimensions."""

from __future__ import annotations

import unicodedata

import click

from gcs_planner.towers import build_tower, get_tower_type, tower_types

_HEADER = ("type", "description", "kV", "kind", "height m", "span m", "base m", "members", "targets")


def tower_rows() -> list[tuple[str, ...]]:
    """One row of strings per tower type, at its nominal height."""
    rows = []
    for name in tower_types():
        t = get_tower_type(name)
        model = build_tower(name, t.nominal_height)
        dims = dict(model.dimensions)
        rows.append((
            name, t.description, f"{t.voltage_kv:g}", t.kind,
            f"{t.min_height:g}-{t.max_height:g} (nom {t.nominal_height:g})",
            f"{dims['crossarm_span']:.1f}", f"{dims['base_width']:.1f}",
            str(len(model.members)), str(len(model.targets)),
        ))
    return rows


def _width(text: str) -> int:
    """Terminal columns of ``text`` (CJK characters take two)."""
    return sum(2 if unicodedata.east_asian_width(c) in "WF" else 1 for c in text)


def _table(rows: list[tuple[str, ...]]) -> str:
    widths = [max(_width(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ("  ".join(c + " " * (w - _width(c)) for c, w in zip(r, widths)) for r in rows)
    return "\n".join(line.rstrip() for line in lines)


@click.command("towers")
def towers() -> None:
    """List the tower types with their main dimensions (at nominal height)."""
    click.echo(_table([_HEADER, *tower_rows()]))
    click.echo("span: crossarm tip to tip; base: root opening; see docs/towers.md")
