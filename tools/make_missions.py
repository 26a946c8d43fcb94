#!/usr/bin/env python3
"""Regenerate the example missions in missions/ from configs/sites/*.yaml (`make missions`).

Each site is planned with its own planner and seed (:data:`PLANNER` None; the default is
our bilayered, docs/planning.md), for ArduPilot; sites with several towers are planned for PX4 too.
(The article's "layered" planner takes about a minute per tower and fails some window
legs; see docs/bench/mission.json.) Output folders: ``missions/<site-file-stem>/``
and ``missions/<site-file-stem>-px4/``. The files are deterministic (seeded planners,
no timestamps) except ``summary.json``'s ``"timing"`` object, which is left out here so
that the golden files only change when behaviour does.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from gcs_planner.app.plan import PlanOutput, plan_site, write_plan_outputs  # noqa: E402
from gcs_planner.config import load_site  # noqa: E402

PLANNER = None  #: None: each site's own planner (the default, bilayered)


def golden(output: PlanOutput) -> PlanOutput:
    """The output without its wall-clock fields (for committed example files)."""
    summary = {k: v for k, v in output.summary.items() if k != "timing"}
    return replace(output, summary=summary)


#: sites with more towers are batch inputs, not examples (a 100-tower line plans for minutes)
MAX_EXAMPLE_TOWERS = 12


def targets(site_files: list[Path]) -> list[tuple[Path, str, str]]:
    """(site file, autopilot, output folder name) for every example to write."""
    out = []
    for path in site_files:
        n = len(load_site(path).towers)
        if n > MAX_EXAMPLE_TOWERS:
            print(f"{path.name}: {n} towers, more than {MAX_EXAMPLE_TOWERS}: no example")
            continue
        out.append((path, "ardupilot", path.stem))
        if n > 1:
            out.append((path, "px4", f"{path.stem}-px4"))
    return out


def make(site_file: Path, autopilot: str, out_dir: Path) -> dict:
    """Plan one example and write it; return its summary."""
    output = golden(plan_site(load_site(site_file), autopilot=autopilot, planner=PLANNER))
    write_plan_outputs(output, out_dir, force=True)  # the committed folders predate the marker
    return output.summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sites", type=Path, default=REPO / "configs" / "sites")
    ap.add_argument("--out", type=Path, default=REPO / "missions")
    args = ap.parse_args(argv)
    for site_file, autopilot, name in targets(sorted(args.sites.glob("*.yaml"))):
        s = make(site_file, autopilot, args.out / name)
        print(f"{name}: {s['viewpoints_planned']} viewpoints, {s['legs']} legs, "
              f"{s['total_length_m']:.0f} m, {s['estimated_flight_time_s'] / 60:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
