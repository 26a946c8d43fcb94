"""The ``planner:`` section of a site or scenario, and a planner name from any source.

A section holds the settings every planner reads (:class:`PlannerParams`'s fields) and
changes to the named preset's algorithm settings. Each algorithm owns its frozen settings
dataclass (:data:`gcs_planner.planning.presets.ALGORITHMS`); an algorithm key is parsed
by that class's type for it and checked against the range table under the class's name
(``LayeredSettings.alpha`` in :mod:`gcs_planner.config.rules`), and
a key the chosen algorithm does not have is refused in one line::

    site.yaml: planner.alpha: not a setting of rrt (planner 'rrt'); its settings: connect_goal, goal_bias (line 9)

:func:`choose_planner` is the one check of a planner name, wherever it comes from (the
file, ``--planner``, a batch job): the error names the file, the key and the presets.
"""

from __future__ import annotations

import typing
from typing import Any

from gcs_planner.config.schema import (
    Where,
    YamlMap,
    expect_mapping,
    parse_fields,
    parse_value,
    reject_unknown,
    resolve_aliases,
)
from gcs_planner.planning.base import Planner
from gcs_planner.planning.common import GENERAL, SettingError, not_a_setting
from gcs_planner.planning.params import PlannerParams
from gcs_planner.planning.presets import (
    PlannerNameError,
    algorithm_of,
    planner_for,
    setting_names,
)


def parse_planner(value: Any, where: Where) -> PlannerParams:
    """The ``planner:`` mapping at ``where`` as :class:`PlannerParams` (ConfigError otherwise)."""
    data = resolve_aliases(PlannerParams, expect_mapping(value, where, list(GENERAL)), where)
    reject_unknown(data, list(GENERAL) + setting_names(), where)
    general = parse_fields(PlannerParams, _only(data, GENERAL), where, skip=("settings",))
    name = general.get("planner", PlannerParams.planner)
    try:
        algorithm = algorithm_of(name)
    except PlannerNameError as exc:
        key = "name" if "name" in value else "planner"
        raise where.key(key, value).error(str(exc)) from None
    hints = typing.get_type_hints(algorithm.settings)
    changes: list[tuple[str, Any]] = []
    for key, raw in data.items():
        if key in GENERAL or raw is None:  # null: the preset's value, as if not written
            continue
        at = where.key(key, data)
        if key not in hints:
            raise at.error(not_a_setting(key, algorithm.settings, f"{algorithm.name} (planner {name!r})").reason)
        changes.append((key, parse_value(hints[key], raw, at, f"{algorithm.settings.__name__}.{key}")))
    return PlannerParams(**general, settings=tuple(changes))


def choose_planner(name: str, params: PlannerParams | None, where: Where) -> Planner:
    """The planner preset ``name`` selects, with ``params``'s settings checked against it.

    The one check of a planner name: a name that is no preset, or a setting of ``params``
    its algorithm does not have, is a ConfigError at ``where`` (the file and key the name
    came from: ``planner.name``, ``--planner``, ``jobs[2].planner``) listing the presets,
    or the algorithm's settings.
    """
    try:
        return planner_for(name, params)
    except (PlannerNameError, SettingError) as exc:
        raise where.error(str(exc)) from None


def _only(data: dict, keys: tuple[str, ...]) -> YamlMap:
    """The entries of ``data`` whose key is in ``keys``, their lines kept."""
    out = YamlMap({k: v for k, v in data.items() if k in keys})
    out.lines = {k: line for k, line in getattr(data, "lines", {}).items() if k in keys}
    return out


__all__ = ["choose_planner", "parse_planner"]
