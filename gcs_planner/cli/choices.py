"""Option types whose choices are known only at run time (and listed by ``--help``)."""

from __future__ import annotations

import click


class PlannerChoice(click.Choice):
    """``--planner NAME``: one of the registered planners, looked up when first needed.

    ``--help`` lists them and a wrong name is a usage error (exit 2) naming them; the
    registry (every planner module) is imported only then, not for every command.
    """

    name = "planner"

    def __init__(self) -> None:  # no super().__init__: ``choices`` is computed lazily
        self.case_sensitive = True

    @property
    def choices(self) -> tuple[str, ...]:  # type: ignore[override]
        import gcs_planner.planning.registry  # noqa: F401  (registers every planner)
        from gcs_planner.planning.base import REGISTRY

        return tuple(sorted(REGISTRY))
