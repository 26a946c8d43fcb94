"""Option types whose choices are known only at run time (and listed by ``--help``)."""

from __future__ import annotations

import math

import click


class PlannerChoice(click.Choice):
    """``--planner NAME``: one of the registered planners, looked up when first needed.

    ``--help`` lists them and a wrong name is a usage error (exit 2) naming them; the
    presets (every planner module) are imported only then, not for every command.
    """

    name = "planner"

    def __init__(self) -> None:  # no super().__init__: ``choices`` is computed lazily
        self.case_sensitive = True

    @property
    def choices(self) -> tuple[str, ...]:  # type: ignore[override]
        from gcs_planner.planning.presets import PRESETS

        return tuple(sorted(PRESETS))


class Number(click.FloatRange):
    """A finite number in a range: click's FloatRange lets ``nan`` through (every
    comparison with it is false), and ``inf`` where a side is open."""

    name = "number"

    def convert(self, value, param, ctx):  # noqa: ANN001, ANN201 - click's signature
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


#: --seed: the site format's seed range (``path --seed -1`` was accepted)
SEED = click.IntRange(0, 2**63 - 1)
