"""Planner presets: a name -> one of the three algorithms with its settings.

Shaped like OMPL: an algorithm is one class with one frozen settings dataclass (its
declared parameters); a preset is a name for an algorithm with some settings changed,
one for each reading the benchmark compares (docs/planning.md). A ``planner:`` section
names a preset and may change any setting of that preset's algorithm; a setting of
another algorithm is refused, so none is silently ignored.

:func:`planner_for` is the one place a name becomes a planner: every caller (the loader,
``plan`` / ``path`` ``--planner``, a batch job's ``planner``, :func:`gcs_planner.app.plan.plan_site`)
goes through it, and :func:`gcs_planner.config.planner_section.choose_planner` words its
refusal as the one-line error naming the file and the key.

The three algorithms:

- ``rrt``: classic RRT (:class:`~gcs_planner.planning.rrt.ClassicRRT`);
- ``layered``: the article's height-layered RRT, its readings as settings
  (:class:`~gcs_planner.planning.layered.LayeredRRT`);
- ``bilayered``: ours, two layered trees joined by straight and two-segment
  connections (:class:`~gcs_planner.planning.bilayered.BiLayered`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

from gcs_planner.planning.bilayered import BiLayered, BiLayeredSettings
from gcs_planner.planning.base import Planner
from gcs_planner.planning.common import GENERAL, SettingError, not_a_setting, with_settings
from gcs_planner.planning.layered import LayeredRRT, LayeredSettings
from gcs_planner.planning.params import PlannerParams
from gcs_planner.planning.rrt import ClassicRRT, RRTSettings


@dataclass(frozen=True)
class Algorithm:
    """One planning algorithm: its class and its settings dataclass."""

    name: str
    cls: Callable[..., Any]  #: (preset name, settings) -> planner
    settings: type
    summary: str


@dataclass(frozen=True)
class Preset:
    """A name for an algorithm with some of its settings changed."""

    name: str
    algorithm: str
    changes: tuple[tuple[str, Any], ...] = ()
    summary: str = ""

    def settings(self) -> Any:
        """The algorithm's settings with this preset's changes."""
        return dataclasses.replace(ALGORITHMS[self.algorithm].settings(), **dict(self.changes))


ALGORITHMS: dict[str, Algorithm] = {
    a.name: a
    for a in (
        Algorithm("rrt", ClassicRRT, RRTSettings, "classic RRT, uniform 3-D samples (LaValle)"),
        Algorithm("layered", LayeredRRT, LayeredSettings, "the article's height-layered RRT, read literally"),
        Algorithm("bilayered", BiLayered, BiLayeredSettings,
                  "ours: two layered trees, long swept extensions, straight and bridge connections"),
    )
}

#: the default of sites and scenarios (docs/planning.md gives the measurement)
DEFAULT = "bilayered"

PRESETS: dict[str, Preset] = {
    p.name: p
    for p in (
        Preset("rrt", "rrt", summary="the classic baseline (goal bias 0.05, as OMPL's RRT)"),
        Preset("rrt-nobias", "rrt", (("goal_bias", 0.0),), "classic RRT without goal bias"),
        Preset("layered", "layered", summary="the article's method: no goal bias, no goal connection"),
        Preset("layered-collisionfail", "layered", (("count_heading_failures", False),),
               "the other reading of newnodeF: only collisions count as failures"),
        Preset("layered-goalbias", "layered", (("goal_bias", 0.05), ("connect_goal", True)),
               "the article's tree with goal bias and a straight goal connection"),
        Preset("bilayered", "bilayered", summary="ours, the default: wide batched rounds"),
        Preset("layered-wide", "bilayered", summary="former name of bilayered's defaults"),
        Preset("layered-reach", "bilayered",
               (("batch", 16), ("uniform_share", 0.1), ("candidates", 8), ("reach_steps", 20), ("connect_cap", 8),
                ("max_reversals", -1)),
               "ours in narrow rounds of 16 samples, runs of 20 steps"),
        Preset("layered-bridge", "bilayered",
               (("batch", 16), ("uniform_share", 0.1), ("candidates", 8), ("reach_steps", 1), ("connect_cap", 8),
                ("max_reversals", -1)),
               "ours in rounds of 16, one step per extension, bridges"),
        Preset("layered-batch", "bilayered",
               (("batch", 16), ("uniform_share", 0.1), ("candidates", 8), ("reach_steps", 1), ("connect_cap", 8),
                ("bridges", False), ("max_reversals", -1)),
               "ours in rounds of 16, one step per extension, straight connections only"),
        Preset("layered-connect", "bilayered",
               (("batch", 1), ("uniform_share", 0.1), ("candidates", 8), ("reach_steps", 1), ("tries", 2),
                ("connect_cap", 2), ("bridges", False), ("max_reversals", -1)),
               "ours one sample at a time, straight connections only"),
    )
}

#: names that were planners once and are no more: the one-line reason
RETIRED = {
    "layered-bridge-step6": "it replaced the file's step by 6 m; use bilayered (runs of reach_steps steps "
                            "swept at once) or set planner.step",
}


class PlannerNameError(ValueError):
    """A name that is no preset (unknown, or retired): the message lists the presets."""


def preset(name: str) -> Preset:
    """The preset called ``name``; :class:`PlannerNameError` naming the known ones."""
    try:
        return PRESETS[name]
    except KeyError:
        pass
    known = ", ".join(PRESETS)
    if name in RETIRED:
        raise PlannerNameError(f"planner {name!r} was removed: {RETIRED[name]} (presets: {known})")
    raise PlannerNameError(f"unknown planner {name!r}; expected one of: {known}")


def algorithm_of(name: str) -> Algorithm:
    """The algorithm preset ``name`` selects (:class:`PlannerNameError` for no preset)."""
    return ALGORITHMS[preset(name).algorithm]


def setting_names() -> list[str]:
    """Every algorithm setting of any algorithm, each once (the article's first)."""
    order = ("layered", "rrt", "bilayered")  # the order docs and messages have always listed
    names = [f.name for a in order for f in dataclasses.fields(ALGORITHMS[a].settings)]
    return list(dict.fromkeys(names))


def resolve(name: str, params: PlannerParams) -> Any:
    """Settings of preset ``name`` with the ones ``params`` changes applied
    (:class:`~gcs_planner.planning.common.SettingError` ``planner.<key>: not a setting of
    <algorithm> ...`` for another algorithm's)."""
    p = preset(name)
    return with_settings(p.settings(), params, f"{p.algorithm} (planner {name!r})")


def planner_for(name: str, params: PlannerParams | None = None) -> Planner:
    """A planner for preset ``name``: its algorithm with the preset's settings.

    The one place a planner name is checked: :class:`PlannerNameError` for no preset,
    :class:`~gcs_planner.planning.common.SettingError` when ``params`` changes a setting
    the preset's algorithm does not have (both ValueError, one line).
    """
    p = preset(name)
    if params is not None:
        resolve(name, params)
    return ALGORITHMS[p.algorithm].cls(name, p.settings())


__all__ = ["ALGORITHMS", "DEFAULT", "GENERAL", "PRESETS", "RETIRED", "Algorithm", "Preset", "PlannerNameError",
           "SettingError", "algorithm_of", "not_a_setting", "planner_for", "preset", "resolve", "setting_names",
           "settings_table"]


def _field_docs(cls: type) -> dict[str, str]:
    """Each field's ``#:`` comment (trailing, or the lines just above it) in ``cls``'s source."""
    import inspect
    import re

    docs: dict[str, str] = {}
    above: list[str] = []
    for line in inspect.getsource(cls).splitlines():
        text = line.strip()
        if text.startswith("#:"):
            above.append(text[2:].strip())
            continue
        m = re.match(r"(\w+): [^=]+=[^#]*(?:#:\s*(.*))?$", text)
        if m:
            docs[m.group(1)] = " ".join(above + ([m.group(2)] if m.group(2) else []))
        above = []
    return docs


def settings_table() -> str:
    """Markdown tables of every algorithm's settings and every preset (docs/planning.md)."""

    out = ["| setting | algorithms | default | meaning |", "| --- | --- | --- | --- |"]
    general = _field_docs(PlannerParams)
    for name in GENERAL:
        out.append(f"| `{name}` | all | `{getattr(PlannerParams(), name)}` | {general.get(name, '')} |")
    rows: dict[str, list[str]] = {}
    for a in ALGORITHMS.values():
        docs = _field_docs(a.settings)
        for f in dataclasses.fields(a.settings):
            rows.setdefault(f.name, []).append(f"{a.name} `{getattr(a.settings(), f.name)}`")
            general.setdefault(f"doc:{f.name}", docs.get(f.name, ""))
    for key, cells in rows.items():
        algos = ", ".join(c.split(" ")[0] for c in cells)
        defaults = ", ".join(cells)
        out.append(f"| `{key}` | {algos} | {defaults} | {general[f'doc:{key}']} |")
    out += ["", "| preset | algorithm | changes | what it is |", "| --- | --- | --- | --- |"]
    for p in PRESETS.values():
        changes = ", ".join(f"`{k}: {v}`" for k, v in p.changes) or "-"
        mark = " (default)" if p.name == DEFAULT else ""
        out.append(f"| `{p.name}`{mark} | {p.algorithm} | {changes} | {p.summary} |")
    return "\n".join(out) + "\n"
