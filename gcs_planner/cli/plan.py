"""``gcs-planner plan SITE -o DIR``: plan the inspection mission and write its files."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import click

from gcs_planner.errors import ConfigError

if TYPE_CHECKING:
    from gcs_planner.config import Site

#: items an ArduCopter stores in its on-board storage without an SD card (PX4: ~2000)
TYPICAL_CAPACITY = 700


@click.command("plan")
@click.argument("site_file", metavar="SITE", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output folder: replaced whole (old or new, never half); a non-empty folder "
                   "that is not a gcs-planner output is refused unless --force.")
@click.option("--autopilot", type=click.Choice(["ardupilot", "px4"]), default="ardupilot",
              show_default=True, help="Mission flavour.")
@click.option("--planner", "planner", default=None,
              help="Planner name (default: the site's planner.planner).")
@click.option("--seed", type=int, default=None, help="Random seed (default: planner.seed).")
@click.option("--no-progress", is_flag=True, help="No progress bars on stderr.")
@click.option("--no-report", is_flag=True, help="Do not write report.html.")
@click.option("--force", is_flag=True,
              help="Write our files into a non-empty folder that is not ours (only our files).")
def plan(site_file: str, out_dir: str, autopilot: str, planner: str | None,
         seed: int | None, no_progress: bool, no_report: bool, force: bool) -> None:
    """Plan SITE's inspection route and write mission.plan, .waypoints, .geojson,
    summary.json and report.html.

    Exits 0 only if every leg passed the dense re-check; 3 when planning failed
    (nothing is written), 2 for a bad site file or option.
    """
    from gcs_planner.config import load_site
    from gcs_planner.outdir import check_writable, folder_lock

    site = load_site(site_file)
    check_writable(Path(out_dir), force=force)  # refuse before minutes of planning
    with folder_lock(Path(out_dir)):  # a second plan into the same folder: a clear error
        _plan_into(site, out_dir, autopilot, planner, seed, no_progress, no_report, force)


def _plan_into(site: "Site", out_dir: str, autopilot: str, planner: str | None, seed: int | None,
               no_progress: bool, no_report: bool, force: bool) -> None:
    from gcs_planner.pipeline import plan_site, write_plan_outputs

    if planner is not None:
        _check_planner(planner)
    output = plan_site(site, autopilot=autopilot, planner=planner, seed=seed,
                       progress=not no_progress)
    for warning in output.warnings:
        click.echo(f"warning: {warning}", err=True)
    items = len(output.mission.items)
    if items > TYPICAL_CAPACITY:
        click.echo(f"warning: {items} mission items: an ArduCopter without an SD card stores about "
                   f"{TYPICAL_CAPACITY}; fly the line in parts (gcs-planner batch with tower slices)",
                   err=True)

    def report(stage: Path) -> None:
        from gcs_planner.report import write_report

        write_report(stage, stage / "report.html", site=site)

    path = write_plan_outputs(output, out_dir, force=force, finish=None if no_report else report,
                              lock=False)
    s = output.summary
    click.echo(
        f"{path}: {s['viewpoints_planned']} viewpoints on {len(s['towers'])} towers, "
        f"{s['legs']} legs ({s['legs_planned']} planned), {s['total_length_m']:.0f} m, "
        f"~{s['estimated_flight_time_s'] / 60:.1f} min, min clearance "
        f"{s['min_clearance_m']} m"
    )


def _check_planner(name: str) -> None:
    """Unknown planner names are a usage error (exit 2), listing the known ones."""
    from gcs_planner.planning.base import get_planner

    try:
        get_planner(name)
    except ValueError as exc:
        raise ConfigError(None, "--planner", str(exc)) from None
